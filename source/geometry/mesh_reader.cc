/**
 * @file mesh_reader.cc
 * gmsh (in-process API) -> MSH 2.2 without the crack curves -> deal.II
 * Triangulation<2> -> Domain.
 *
 * Notes on gmsh 4.8.4, found by testing:
 * - "-setnumber NAME VALUE" passed through gmsh::initialize(argc, argv)
 *   persists across gmsh::finalize()/initialize() in one process, so a later
 *   read would silently keep an old override; and onelab::setNumber does not
 *   reach a DefineConstant without a Name attribute. Overrides are therefore
 *   written as plain assignments into a small wrapper .geo that Includes the
 *   user's file: DefineConstant leaves an already defined name alone.
 * - With the API's default General.AbortOnError = 2, errors are thrown as
 *   std::string from inside the parser, which then leaves the rest of the
 *   faulty line in its lexer buffer: the next file parsed in the process
 *   (even after finalize/initialize) starts with those tokens and fails. So
 *   AbortOnError is set to 0 and errors are collected from gmsh's logger
 *   after each step. Opening a missing file is not an error for gmsh, and a
 *   file that is no mesh is parsed as a .geo script, so both are checked
 *   here first.
 * - DefineConstant values of parameters with a Name are kept in the ONELAB
 *   database, which survives finalize(); a later file using the same Name
 *   would silently get the old value instead of its default. The database is
 *   cleared at the start and end of each session.
 * - initialize/finalize may be called repeatedly; each read_domain call runs
 *   one session (under a process-wide mutex, gmsh is not thread-safe) and
 *   clears the model and ONELAB before finalizing, so no state leaks.
 * - model::removePhysicalGroups fails on a model read from a .msh file
 *   ("Physical curve N does not exist"), so the crack elements are dropped
 *   from the written MSH 2.2 text instead, which is then read from a string
 *   stream.
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/base/text.h>
#include <peridsif/geometry/gmsh_support.h>
#include <peridsif/geometry/mesh_reader.h>

#include <deal.II/base/exceptions.h>
#include <deal.II/grid/grid_in.h>
#include <deal.II/grid/tria.h>

#include <gmsh.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>

namespace peridsif::geometry
{
  namespace
  {
    namespace fs = std::filesystem;


    using text::one_line;

    std::string join(const std::vector<std::string> &names)
    {
      if (names.empty())
        return "none";
      std::string result;
      for (const auto &name : names)
        result += (result.empty() ? "" : ", ") + name;
      return result;
    }

    using geometry::GmshSession;
    using geometry::TemporaryDirectory;
    using geometry::gmsh_call;

    std::string lower_extension(const fs::path &path)
    {
      std::string extension = path.extension().string();
      std::transform(extension.begin(), extension.end(), extension.begin(),
                     [](unsigned char c) { return std::tolower(c); });
      return extension;
    }

    /// Throw if the .geo @p file includes itself, directly or through the
    /// files it includes (gmsh would recurse without end). @p chain: the
    /// files that include it, outermost first.
    void check_includes(const fs::path &file, std::vector<fs::path> &chain)
    {
      std::error_code error;
      const fs::path  canonical = fs::weakly_canonical(file, error);
      if (!chain.empty())
        {
          const std::string top = chain.front().string();
          require(std::find(chain.begin(), chain.end(), canonical) == chain.end(),
                  "mesh file '" + top + "' includes '" + canonical.string() +
                    "' within itself (an endless Include)");
          require(chain.size() < 32, "mesh file '" + top + "' nests Include more than 32 deep");
        }
      std::ifstream in(canonical);
      if (!in)
        return; // gmsh reports a missing include itself
      std::stringstream text;
      text << in.rdbuf();
      const std::string source = text.str();
      static const std::regex include("Include\\s*\"([^\"]*)\"");
      chain.push_back(canonical);
      for (auto it = std::sregex_iterator(source.begin(), source.end(), include);
           it != std::sregex_iterator(); ++it)
        {
          fs::path included((*it)[1].str());
          if (included.is_relative())
            included = canonical.parent_path() / included;
          check_includes(included, chain);
        }
      chain.pop_back();
    }

    /// Check the file and the overrides; return the extension (".geo" or ".msh").
    std::string check_options(const MeshOptions &options)
    {
      const fs::path path(options.file);
      require(!options.file.empty(), "no mesh file given");
      std::error_code error;
      require(fs::exists(path, error), "mesh file '" + options.file + "' does not exist");
      require(fs::is_regular_file(path, error), "mesh file '" + options.file + "' is not a regular file");
      std::ifstream probe(path);
      require(probe.good(), "mesh file '" + options.file + "' cannot be read");
      const std::string extension = lower_extension(path);
      require(extension == ".geo" || extension == ".msh",
              "mesh file '" + options.file + "' has extension '" + extension +
                "': expected .geo (gmsh geometry, meshed here) or .msh (gmsh mesh)");
      require(std::isfinite(options.mesh_size) && options.mesh_size >= 0.,
              "mesh size must be >= 0 (0: the file's own `lc`), got " + std::to_string(options.mesh_size));
      if (extension == ".msh")
        {
          require(options.constants.empty() && options.mesh_size == 0.,
                  "constants and mesh size apply to .geo files only, not to the mesh '" + options.file + "'");
          std::string first;
          while (first.empty() && std::getline(probe, first))
            first = one_line(first);
          require(first.rfind("$MeshFormat", 0) == 0,
                  "'" + options.file + "' is not a gmsh mesh file (it does not start with $MeshFormat)");
        }
      else
        {
          std::vector<fs::path> chain;
          check_includes(path, chain);
          // Each override must be declared by DefineConstant in the file.
          std::stringstream text;
          text << probe.rdbuf();
          const std::string source = text.str();
          std::map<std::string, double> overrides = options.constants;
          if (options.mesh_size > 0.)
            overrides["lc"] = options.mesh_size;
          const bool has_define = source.find("DefineConstant") != std::string::npos;
          for (const auto &[name, value] : overrides)
            {
              require(std::regex_match(name, std::regex("[A-Za-z_][A-Za-z0-9_]*")),
                      "constant name '" + name + "' for '" + options.file +
                        "' is not a valid gmsh identifier");
              require(std::isfinite(value),
                      "constant '" + name + "' for '" + options.file + "' must be finite");
              const std::regex declaration("(^|[^A-Za-z0-9_])" + name + "\\s*=\\s*\\{");
              require(has_define && std::regex_search(source, declaration),
                      "constant '" + name + "' is not declared with DefineConstant in '" + options.file +
                        "'" + (name == "lc" ? " (needed for a mesh size override)" : ""));
            }
        }
      return extension;
    }

    /// Coordinates of a gmsh node.
    Point2 node_coordinates(const std::size_t tag)
    {
      std::vector<double> coordinates, parametric;
      gmsh::model::mesh::getNode(tag, coordinates, parametric);
      return {coordinates.at(0), coordinates.at(1)};
    }

    /**
     * The crack of physical curve group (1, @p tag): its line elements
     * chained into one polyline, oriented like the elements, with collinear
     * interior vertices dropped.
     */
    std::vector<Point2> crack_polyline(const int tag, const std::string &name, const std::string &file)
    {
      std::vector<int> entities;
      gmsh::model::getEntitiesForPhysicalGroup(1, tag, entities);
      std::vector<std::pair<std::size_t, std::size_t>> lines;
      for (const int entity : entities)
        {
          std::vector<int>                      types;
          std::vector<std::vector<std::size_t>> element_tags, node_tags;
          gmsh::model::mesh::getElements(types, element_tags, node_tags, 1, entity);
          for (std::size_t t = 0; t < types.size(); ++t)
            {
              // 2-node lines (1) and 3-node lines (8): the first two nodes are the ends.
              const std::size_t n_nodes = types[t] == 1 ? 2 : types[t] == 8 ? 3 : 0;
              require(n_nodes > 0, "crack group '" + name + "' of '" + file + "' holds non-line elements");
              for (std::size_t k = 0; k + n_nodes <= node_tags[t].size(); k += n_nodes)
                lines.emplace_back(node_tags[t][k], node_tags[t][k + 1]);
            }
        }
      require(!lines.empty(), "crack group '" + name + "' of '" + file + "' has no mesh line elements");

      std::map<std::size_t, std::vector<std::size_t>> neighbours;
      std::set<std::size_t>                           first_nodes;
      for (const auto &[a, b] : lines)
        {
          neighbours[a].push_back(b);
          neighbours[b].push_back(a);
          first_nodes.insert(a);
        }
      std::vector<std::size_t> ends;
      for (const auto &[node, adjacent] : neighbours)
        {
          require(adjacent.size() <= 2,
                  "crack group '" + name + "' of '" + file + "' is branched (one polyline per crack group)");
          if (adjacent.size() == 1)
            ends.push_back(node);
        }
      require(!ends.empty(), "crack group '" + name + "' of '" + file + "' is a closed curve");
      require(ends.size() == 2,
              "crack group '" + name + "' of '" + file + "' is made of several disjoint pieces");
      // Start at the end that begins an element, so the polyline follows the curve.
      std::size_t current = first_nodes.count(ends[0]) ? ends[0] : ends[1];
      std::size_t previous = std::numeric_limits<std::size_t>::max();
      std::vector<Point2> chain;
      for (std::size_t step = 0; step <= lines.size(); ++step)
        {
          chain.push_back(node_coordinates(current));
          std::size_t next = previous;
          for (const std::size_t n : neighbours[current])
            if (n != previous)
              next = n;
          if (next == previous)
            break;
          previous = current;
          current = next;
        }
      require(chain.size() == lines.size() + 1,
              "crack group '" + name + "' of '" + file + "' is made of several disjoint pieces");

      // Drop interior vertices where the polyline goes straight on.
      std::vector<Point2> polyline{chain.front()};
      for (std::size_t i = 1; i + 1 < chain.size(); ++i)
        {
          const Point2 u = chain[i] - polyline.back();
          const Point2 v = chain[i + 1] - chain[i];
          if (u.norm() == 0.)
            continue; // a repeated point (a segment of zero length)
          if (std::abs(cross(u, v)) > 1e-10 * u.norm() * v.norm() || dot(u, v) <= 0.)
            polyline.push_back(chain[i]);
        }
      if ((chain.back() - polyline.back()).norm() > 0. || polyline.size() == 1)
        polyline.push_back(chain.back());
      require((polyline.back() - polyline.front()).norm() > 0. || polyline.size() > 2,
              "crack group '" + name + "' of '" + file + "' has zero length");
      // A crack that crosses, touches or folds back over itself has no two faces.
      for (std::size_t i = 0; i + 1 < polyline.size(); ++i)
        for (std::size_t j = i + 1; j + 1 < polyline.size(); ++j)
          {
            const Point2 u = polyline[i + 1] - polyline[i], v = polyline[j + 1] - polyline[j];
            const bool   meets =
              j == i + 1 ? std::abs(cross(u, v)) <= 1e-10 * u.norm() * v.norm() && dot(u, v) < 0. :
                           segments_intersect(polyline[i], polyline[i + 1], polyline[j],
                                              polyline[j + 1]);
            if (meets)
              {
                std::ostringstream message;
                message << "crack group '" << name << "' of '" << file
                        << "' crosses or folds back over itself (its segments " << i + 1
                        << " and " << j + 1 << ", from " << polyline[i].x << ' ' << polyline[i].y
                        << " and " << polyline[j].x << ' ' << polyline[j].y << ")";
                throw Error(message.str());
              }
          }
      return polyline;
    }

    struct GmshGroups
    {
      std::map<int, std::string>       curve_names;   // boundary physical curves: tag -> name
      std::vector<std::string>         crack_names;   // the selected cracks, in order
      std::vector<int>                 crack_tags;    // same order
      std::vector<std::vector<Point2>> crack_polylines;
      std::set<int>                    excluded_tags; // selected cracks and all crack* groups
    };

    /// Mesh or load the file in the current gmsh session, extract the cracks and
    /// write the whole mesh to @p msh_path (MSH 2.2 ascii).
    GmshGroups run_gmsh(const MeshOptions &options, const std::string &extension,
                        const fs::path &directory, const fs::path &msh_path)
    {
      const std::string &file = options.file;
      gmsh_call("open", file, [&] {
        std::map<std::string, double> overrides = options.constants;
        if (options.mesh_size > 0.)
          overrides["lc"] = options.mesh_size;
        geometry::open_with_overrides(file, overrides, directory / "overrides.geo");
      });
      if (extension == ".geo")
        {
          // A plate of 1e308 m (a DefineConstant overridden so) would be meshed for ever.
          double x0 = 0., y0 = 0., z0 = 0., x1 = 0., y1 = 0., z1 = 0.;
          gmsh_call("measure", file,
                    [&] { gmsh::model::getBoundingBox(-1, -1, x0, y0, z0, x1, y1, z1); });
          const double extent = std::max(x1 - x0, y1 - y0);
          if (!(extent <= 1e3))
            {
              std::ostringstream message;
              message << "the plate of '" << file << "' spans " << extent
                      << " m, more than 1 km (see Geometry/Mesh parameters)";
              throw Error(message.str());
            }
          gmsh_call("mesh", file, [&] { gmsh::model::mesh::generate(2); });
        }

      GmshGroups groups;
      gmsh_call("read the physical groups of", file, [&] {
        gmsh::vectorpair dim_tags;
        gmsh::model::getPhysicalGroups(dim_tags);
        std::vector<std::string> surfaces, curves;
        bool                     plate = false;
        std::size_t              n_plate_elements = 0;
        for (const auto &[dim, tag] : dim_tags)
          {
            std::string name;
            gmsh::model::getPhysicalName(dim, tag, name);
            if (dim == 2)
              surfaces.push_back(name.empty() ? "(unnamed " + std::to_string(tag) + ")" : name);
            if (dim == 2 && name == "plate")
              {
                plate = true;
                std::vector<int> entities;
                gmsh::model::getEntitiesForPhysicalGroup(2, tag, entities);
                for (const int entity : entities)
                  {
                    std::vector<int>                      types;
                    std::vector<std::vector<std::size_t>> element_tags, node_tags;
                    gmsh::model::mesh::getElements(types, element_tags, node_tags, 2, entity);
                    for (const auto &tags : element_tags)
                      n_plate_elements += tags.size();
                  }
              }
            if (dim == 1)
              {
                groups.curve_names[tag] = name;
                if (!name.empty())
                  curves.push_back(name);
              }
          }
        require(plate, "'" + file + "' has no physical surface named \"plate\" (physical surfaces: " +
                         join(surfaces) + ")");
        require(n_plate_elements > 0, "the physical surface \"plate\" of '" + file + "' has no 2D elements");

        if (options.crack_groups.empty())
          {
            for (const auto &[tag, name] : groups.curve_names)
              if (name.rfind("crack", 0) == 0)
                groups.crack_names.push_back(name);
            std::sort(groups.crack_names.begin(), groups.crack_names.end());
          }
        else
          groups.crack_names = options.crack_groups;
        for (const std::string &name : groups.crack_names)
          {
            int found = 0;
            for (const auto &[tag, curve] : groups.curve_names)
              if (curve == name)
                found = tag;
            require(found != 0, "crack group '" + name + "' is not a physical curve of '" + file +
                                  "' (physical curves: " + join(curves) + ")");
            require(std::count(groups.crack_tags.begin(), groups.crack_tags.end(), found) == 0,
                    "crack group '" + name + "' is listed twice for '" + file + "'");
            groups.crack_tags.push_back(found);
            groups.crack_polylines.push_back(crack_polyline(found, name, file));
          }

        // The plate mesh for deal.II: everything; the cracks (selected or
        // named crack*) are dropped from the text afterwards (see filter_msh).
        groups.excluded_tags.insert(groups.crack_tags.begin(), groups.crack_tags.end());
        for (const auto &[tag, name] : groups.curve_names)
          if (name.rfind("crack", 0) == 0)
            groups.excluded_tags.insert(tag);
        for (const int tag : groups.excluded_tags)
          groups.curve_names.erase(tag);
        gmsh::option::setNumber("Mesh.MshFileVersion", 2.2);
        gmsh::option::setNumber("Mesh.Binary", 0);
        gmsh::option::setNumber("Mesh.SaveAll", 0);
        gmsh::write(msh_path.string());
      });
      return groups;
    }

    /**
     * The MSH 2.2 file @p path with only what deal.II should see: its 2D
     * elements and the line elements of the boundary curves. Dropped: point
     * elements, line elements of the physical curves @p excluded_tags (the
     * cracks), and line elements with a node on no 2D element (curves not in
     * the surface, e.g. other cracks that are not embedded).
     */
    std::string filter_msh(const fs::path &path, const std::set<int> &excluded_tags, const std::string &file)
    {
      std::ifstream in(path);
      require(in.good(), "cannot read back the mesh written by gmsh for '" + file + "'");
      const std::set<long> line_types{1, 8, 26, 27, 28};
      std::ostringstream   out;
      std::string          line;
      bool                 found = false;
      while (std::getline(in, line))
        {
          out << line << '\n';
          if (line.rfind("$Elements", 0) != 0)
            continue;
          found = true;
          std::size_t n_elements = 0;
          require(static_cast<bool>(in >> n_elements), "malformed $Elements in the mesh of '" + file + "'");
          std::getline(in, line); // rest of the count line
          struct Element
          {
            std::string       text;
            long              type = 0;
            long              physical = 0;
            std::vector<long> nodes;
          };
          std::vector<Element> elements(n_elements);
          std::set<long>       surface_nodes;
          for (Element &element : elements)
            {
              require(static_cast<bool>(std::getline(in, element.text)),
                      "truncated $Elements in the mesh of '" + file + "'");
              std::istringstream fields(element.text);
              long               number = 0, n_tags = 0;
              fields >> number >> element.type >> n_tags;
              for (long t = 0; t < n_tags; ++t)
                {
                  long tag = 0;
                  fields >> tag;
                  if (t == 0)
                    element.physical = tag;
                }
              for (long node = 0; fields >> node;)
                element.nodes.push_back(node);
              require(!element.nodes.empty(), "malformed element line in the mesh of '" + file + "'");
              if (element.type != 15 && line_types.count(element.type) == 0)
                surface_nodes.insert(element.nodes.begin(), element.nodes.end());
            }
          std::vector<const std::string *> kept;
          for (const Element &element : elements)
            {
              if (element.type == 15)
                continue;
              if (line_types.count(element.type))
                {
                  if (excluded_tags.count(static_cast<int>(element.physical)))
                    continue;
                  if (!std::all_of(element.nodes.begin(), element.nodes.end(),
                                   [&](const long node) { return surface_nodes.count(node) > 0; }))
                    continue;
                }
              kept.push_back(&element.text);
            }
          out << kept.size() << '\n';
          for (const std::string *text : kept)
            out << *text << '\n';
        }
      require(found, "the mesh written by gmsh for '" + file + "' has no $Elements section");
      return out.str();
    }

    /// The boundary of @p triangulation as rings, and the boundary id of each ring segment.
    void boundary_rings(const dealii::Triangulation<2> &triangulation, const std::string &file,
                        std::vector<std::vector<Point2>> &rings,
                        std::vector<std::vector<dealii::types::boundary_id>> &ring_ids)
    {
      const auto &vertices = triangulation.get_vertices();
      // Boundary faces as (vertex, vertex, boundary id); up to two per vertex.
      struct Face
      {
        unsigned int                 v0, v1;
        dealii::types::boundary_id id;
      };
      std::vector<Face>                          faces;
      std::map<unsigned int, std::vector<std::size_t>> at_vertex;
      for (const auto &cell : triangulation.active_cell_iterators())
        for (const unsigned int f : cell->face_indices())
          if (cell->face(f)->at_boundary())
            {
              const auto face = cell->face(f);
              faces.push_back({face->vertex_index(0), face->vertex_index(1), face->boundary_id()});
              at_vertex[faces.back().v0].push_back(faces.size() - 1);
              at_vertex[faces.back().v1].push_back(faces.size() - 1);
            }
      require(!faces.empty(), "the mesh of '" + file + "' has no boundary");
      for (const auto &[vertex, incident] : at_vertex)
        if (incident.size() != 2)
          {
            std::ostringstream message;
            message << "the boundary of the mesh of '" << file << "' is not a set of simple closed curves ("
                    << incident.size() << " boundary faces meet at (" << vertices[vertex][0] << ", "
                    << vertices[vertex][1] << "))";
            throw Error(message.str());
          }

      std::vector<bool> used(faces.size(), false);
      for (std::size_t start = 0; start < faces.size(); ++start)
        {
          if (used[start])
            continue;
          std::vector<unsigned int>                ring_vertices;
          std::vector<dealii::types::boundary_id> ids;
          std::size_t                              face = start;
          unsigned int                             vertex = faces[start].v0;
          while (!used[face])
            {
              used[face] = true;
              ring_vertices.push_back(vertex);
              ids.push_back(faces[face].id);
              vertex = faces[face].v0 == vertex ? faces[face].v1 : faces[face].v0;
              const auto &incident = at_vertex[vertex];
              face = incident[0] == face ? incident[1] : incident[0];
            }
          std::vector<Point2> ring;
          for (const unsigned int v : ring_vertices)
            ring.push_back({vertices[v][0], vertices[v][1]});
          rings.push_back(std::move(ring));
          ring_ids.push_back(std::move(ids));
        }

      // Outer ring (largest |area|) first and counter-clockwise, holes clockwise.
      std::size_t outer = 0;
      for (std::size_t r = 1; r < rings.size(); ++r)
        if (std::abs(signed_area(rings[r])) > std::abs(signed_area(rings[outer])))
          outer = r;
      std::swap(rings[0], rings[outer]);
      std::swap(ring_ids[0], ring_ids[outer]);
      for (std::size_t r = 0; r < rings.size(); ++r)
        {
          auto &ring = rings[r];
          auto &ids = ring_ids[r];
          const bool counter_clockwise = signed_area(ring) > 0.;
          if (counter_clockwise != (r == 0))
            {
              // Segment i runs from vertex i to i+1; reversed, from i+1 to i.
              std::reverse(ring.begin(), ring.end());
              std::reverse(ids.begin(), ids.end());
              std::rotate(ids.begin(), ids.begin() + 1, ids.end());
            }
          // Start at a change of boundary id, if any, so named edges come out contiguous.
          for (std::size_t i = 0; i < ids.size(); ++i)
            if (ids[i] != ids[(i + ids.size() - 1) % ids.size()])
              {
                std::rotate(ring.begin(), ring.begin() + i, ring.end());
                std::rotate(ids.begin(), ids.begin() + i, ids.end());
                break;
              }
        }
    }
  } // namespace

  Domain read_domain(const MeshOptions &options)
  {
    dealii::Triangulation<2>                          triangulation;
    std::map<std::string, dealii::types::boundary_id> boundary_ids;
    return read_domain(options, triangulation, boundary_ids);
  }

  Domain read_domain(const MeshOptions &options, dealii::Triangulation<2> &triangulation,
                     std::map<std::string, dealii::types::boundary_id> &boundary_ids)
  {
    const std::string  extension = check_options(options);
    const std::string &file = options.file;
    TemporaryDirectory directory("peridsif-mesh");
    const fs::path     msh_path = directory.path / "plate.msh";

    GmshGroups groups;
    {
      GmshSession session;
      groups = run_gmsh(options, extension, directory.path, msh_path);
    }

    // deal.II's stream reader.
    triangulation.clear();
    try
      {
        std::istringstream in(filter_msh(msh_path, groups.excluded_tags, file));
        dealii::GridIn<2>  grid_in;
        grid_in.attach_triangulation(triangulation);
        grid_in.read_msh(in);
      }
    catch (const Error &)
      {
        throw;
      }
    catch (const dealii::ExceptionBase &e)
      {
        triangulation.clear();
        throw Error("deal.II cannot read the mesh of '" + file + "': " + one_line(e.get_exc_name()) + " " +
                    one_line(e.what()));
      }
    catch (const std::exception &e)
      {
        triangulation.clear();
        throw Error("deal.II cannot read the mesh of '" + file + "': " + one_line(e.what()));
      }
    require(triangulation.n_active_cells() > 0, "the mesh of '" + file + "' has no 2D elements");

    // Boundary rings and named edges.
    Domain                                               domain;
    std::vector<std::vector<dealii::types::boundary_id>> ring_ids;
    boundary_rings(triangulation, file, domain.rings, ring_ids);
    boundary_ids.clear();
    for (const auto &[tag, name] : groups.curve_names)
      if (!name.empty())
        boundary_ids[name] = static_cast<dealii::types::boundary_id>(tag);
    for (std::size_t r = 0; r < domain.rings.size(); ++r)
      {
        const auto &ring = domain.rings[r];
        for (std::size_t i = 0; i < ring.size(); ++i)
          {
            const auto name = groups.curve_names.find(static_cast<int>(ring_ids[r][i]));
            if (name != groups.curve_names.end() && !name->second.empty())
              domain.edges[name->second].push_back({ring[i], ring[(i + 1) % ring.size()]});
          }
      }
    // Holes must lie inside the outer ring (a single connected plate).
    Domain outer_only;
    outer_only.rings = {domain.rings.front()};
    for (std::size_t r = 1; r < domain.rings.size(); ++r)
      require(outer_only.contains(domain.rings[r].front()),
              "the mesh of '" + file + "' has several disconnected parts");

    // Cracks and tips.
    const auto [lo, hi] = domain.bounding_box();
    const double tolerance = 1e-6 * (hi - lo).norm();
    for (std::size_t c = 0; c < groups.crack_names.size(); ++c)
      {
        Crack crack;
        crack.name = groups.crack_names[c];
        crack.vertices = groups.crack_polylines[c];
        for (const Point2 &v : crack.vertices)
          if (!domain.contains(v, tolerance))
            {
              std::ostringstream message;
              message << "crack '" << crack.name << "' of '" << file << "' has a vertex (" << v.x << ", " << v.y
                      << ") outside the domain";
              throw Error(message.str());
            }
        const std::size_t n = crack.vertices.size();
        const auto add_tip = [&](const Point2 &tip, const Point2 &previous) {
          if (domain.distance_to_boundary(tip) > tolerance)
            {
              const Point2 direction = tip - previous;
              crack.tips.push_back(tip);
              crack.tip_directions.push_back(direction * (1. / direction.norm()));
            }
        };
        add_tip(crack.vertices.front(), crack.vertices[1]);
        add_tip(crack.vertices.back(), crack.vertices[n - 2]);
        domain.cracks.push_back(std::move(crack));
      }
    return domain;
  }
} // namespace peridsif::geometry
