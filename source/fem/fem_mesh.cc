/**
 * @file fem_mesh.cc
 * gmsh (.geo, cracks embedded, tip size field, quadrilaterals, Plugin(Crack))
 * -> MSH 2.2 -> deal.II Triangulation<2>.
 *
 * Notes on gmsh 4.8.4, found by testing:
 * - Plugin(Crack) keeps the crack's line elements on the "positive" side and
 *   puts duplicated ones, on the new nodes, in a NEW discrete curve that
 *   belongs to no physical group; it is given one here and its faces are
 *   renumbered to the crack's tag after reading, so both lips share one id.
 * - A crack end on the boundary stays sealed unless it is in the physical
 *   point group OpenBoundaryPhysicalGroup; such groups are created here.
 * - Plugin options persist between runs: every option is set before each run.
 * - Distance field option "PointsList" and Threshold option "InField" exist
 *   in 4.8 (they are the names of later releases too).
 */
#include <peridsif/base/exceptions.h>
#include <peridsif/base/text.h>
#include <peridsif/fem/fem_mesh.h>
#include <peridsif/geometry/gmsh_support.h>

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
#include <functional>
#include <iomanip>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>

namespace peridsif::fem
{
  namespace
  {
    namespace fs = std::filesystem;


    using text::one_line;

    using geometry::TemporaryDirectory;

    using geometry::GmshSession;

    /// gmsh_call() for the FEM mesh (its messages say so).
    void gmsh_call(const std::string &what, const std::string &file,
                   const std::function<void()> &f)
    {
      geometry::gmsh_call(what, file, f, " for the FEM mesh");
    }

    bool declares_constant(const std::string &source, const std::string &name)
    {
      return source.find("DefineConstant") != std::string::npos &&
             std::regex_search(source, std::regex("(^|[^A-Za-z0-9_])" + name + "\\s*=\\s*\\{"));
    }

    Point2 point_coordinates(const int tag)
    {
      std::vector<double> coordinates;
      gmsh::model::getValue(0, tag, {}, coordinates);
      return {coordinates.at(0), coordinates.at(1)};
    }

    double polyline_length(const std::vector<Point2> &vertices)
    {
      double length = 0.;
      for (std::size_t i = 0; i + 1 < vertices.size(); ++i)
        length += (vertices[i + 1] - vertices[i]).norm();
      return length;
    }

    /// Distance from @p p to the polyline @p vertices.
    double distance_to_polyline(const Point2 &p, const std::vector<Point2> &vertices)
    {
      double best = std::numeric_limits<double>::max();
      for (std::size_t i = 0; i + 1 < vertices.size(); ++i)
        {
          const Point2 d  = vertices[i + 1] - vertices[i];
          const double t  = std::clamp(dot(p - vertices[i], d) / d.norm_square(), 0., 1.);
          best            = std::min(best, (p - (vertices[i] + d * t)).norm());
        }
      return best;
    }
  } // namespace

  geometry::Domain create_cracked_mesh(const FemMeshOptions &options,
                                       dealii::Triangulation<2> &triangulation,
                                       std::map<std::string, dealii::types::boundary_id> &boundary_ids)
  {
    const std::string &file = options.geometry.file;
    require(std::isfinite(options.element_size) && options.element_size > 0.,
            "FEM element size must be > 0 (m)");
    require(std::isfinite(options.tip_element_size) && options.tip_element_size > 0. &&
              options.tip_element_size <= options.element_size,
            "FEM tip element size must satisfy 0 < tip element size <= element size (m)");
    require(std::isfinite(options.refinement_radius) && options.refinement_radius > 0.,
            "FEM refinement radius must be > 0 (m)");
    {
      std::string extension = fs::path(file).extension().string();
      std::transform(extension.begin(), extension.end(), extension.begin(),
                     [](unsigned char c) { return std::tolower(c); });
      require(extension == ".geo", "the FEM model needs a .geo file (its cracks are embedded and "
                                   "opened by gmsh), got '" + file + "'");
    }

    // The geometry as the particle code sees it (this also validates the file,
    // its overrides and its crack groups).
    // Meshed at the FEM's coarse size (the file's own lc may be far finer than
    // needed for a large plate); only the boundary and the cracks are used.
    std::string source;
    {
      std::ifstream     in(file);
      std::stringstream text;
      text << in.rdbuf();
      source = text.str();
    }
    geometry::MeshOptions domain_options = options.geometry;
    if (declares_constant(source, "lc"))
      domain_options.mesh_size = 2. * options.element_size;
    geometry::Domain domain = geometry::read_domain(domain_options);
    const auto [lo, hi]     = domain.bounding_box();
    const double tolerance  = 1e-6 * (hi - lo).norm();

    const bool file_embeds = declares_constant(source, "embed_crack");

    TemporaryDirectory directory("peridsif-fem");
    const fs::path     msh_path = directory.path / "plate_fem.msh";
    // gmsh tags of the cracks (in domain.cracks order) and the physical tag of
    // the other lip of each, to be renumbered.
    std::map<int, int> lip_to_crack;
    std::map<int, std::string> curve_names;
    {
      GmshSession session;
      gmsh_call("open", file, [&] {
        std::map<std::string, double> overrides = options.geometry.constants;
        if (declares_constant(source, "lc"))
          overrides["lc"] = 2. * options.element_size;
        if (file_embeds)
          overrides["embed_crack"] = 1.;
        geometry::open_with_overrides(file, overrides, directory.path / "fem_overrides.geo");
      });

      // The running paths: straight curves from the tip's gmsh point through
      // the polyline (built-in kernel, as the .geo files), synchronised before
      // the groups are read.
      std::vector<std::vector<int>> path_curves(options.paths.size());
      std::vector<int>              path_crack(options.paths.size(), -1);
      if (!options.paths.empty())
        gmsh_call("add the running paths to", file, [&] {
          gmsh::vectorpair points;
          gmsh::model::getEntities(points, 0);
          for (std::size_t p = 0; p < options.paths.size(); ++p)
            {
              const auto &path = options.paths[p];
              require(path.size() >= 2, "a running path needs at least two points");
              // A path from the crack's first vertex runs against the crack
              // curve: its lines are added reversed, so that the line elements
              // of crack and path point one way and Plugin(Crack), which opens
              // each element towards its positive side (normal z x tangent),
              // duplicates the path's nodes on the same side as the crack's.
              bool reversed = false;
              for (std::size_t c = 0; c < domain.cracks.size(); ++c)
                for (const Point2 &tip : domain.cracks[c].tips)
                  if ((tip - path.front()).norm() <= tolerance)
                    {
                      path_crack[p] = static_cast<int>(c);
                      reversed      = (tip - domain.cracks[c].vertices.front()).norm() <= tolerance;
                    }
              int start = 0;
              for (const auto &[dim, tag] : points)
                if ((point_coordinates(tag) - path.front()).norm() <= tolerance)
                  start = tag;
              require(path_crack[p] >= 0 && start != 0,
                      "the running path from (" + std::to_string(path.front().x) + ", " +
                        std::to_string(path.front().y) + ") does not start at a crack tip of '" +
                        file + "'");
              int previous = start;
              for (std::size_t k = 1; k < path.size(); ++k)
                {
                  const int next = gmsh::model::geo::addPoint(path[k].x, path[k].y, 0.);
                  path_curves[p].push_back(reversed ? gmsh::model::geo::addLine(next, previous) :
                                                      gmsh::model::geo::addLine(previous, next));
                  previous = next;
                }
            }
          gmsh::model::geo::synchronize();
        });

      std::vector<int> crack_tags(domain.cracks.size(), 0);
      std::vector<std::vector<int>> crack_curves(domain.cracks.size());
      // Physical point group of the crack ends on the boundary (0: none).
      std::vector<int> open_groups(domain.cracks.size(), 0);
      gmsh_call("prepare", file, [&] {
        gmsh::vectorpair groups;
        gmsh::model::getPhysicalGroups(groups);
        std::vector<int> plate_surfaces;
        for (const auto &[dim, tag] : groups)
          {
            std::string name;
            gmsh::model::getPhysicalName(dim, tag, name);
            if (dim == 1)
              curve_names[tag] = name;
            if (dim == 2 && name == "plate")
              gmsh::model::getEntitiesForPhysicalGroup(2, tag, plate_surfaces);
            for (std::size_t c = 0; c < domain.cracks.size(); ++c)
              if (dim == 1 && name == domain.cracks[c].name)
                crack_tags[c] = tag;
          }
        for (std::size_t c = 0; c < domain.cracks.size(); ++c)
          {
            require(crack_tags[c] != 0, "crack group '" + domain.cracks[c].name +
                                          "' is not a physical curve of '" + file + "'");
            gmsh::model::getEntitiesForPhysicalGroup(1, crack_tags[c], crack_curves[c]);
          }
        if (!file_embeds && !domain.cracks.empty())
          {
            require(plate_surfaces.size() == 1,
                    "'" + file + "' declares no DefineConstant embed_crack and its plate has " +
                      std::to_string(plate_surfaces.size()) +
                      " surfaces: cannot embed the cracks for the FEM mesh");
            for (const auto &curves : crack_curves)
              gmsh::model::mesh::embed(1, curves, 2, plate_surfaces.front());
          }

        if (!options.paths.empty())
          {
            require(plate_surfaces.size() == 1,
                    "'" + file + "' has " + std::to_string(plate_surfaces.size()) +
                      " plate surfaces: a running path needs a single one");
            for (std::size_t p = 0; p < options.paths.size(); ++p)
              {
                gmsh::model::mesh::embed(1, path_curves[p], 2, plate_surfaces.front());
                // The path joins its crack's group, so that Plugin(Crack)
                // opens both in one run (the tip between them is opened too).
                const int   c    = path_crack[p];
                std::vector<int> curves;
                gmsh::model::getEntitiesForPhysicalGroup(1, crack_tags[c], curves);
                curves.insert(curves.end(), path_curves[p].begin(), path_curves[p].end());
                gmsh::model::removePhysicalGroups({{1, crack_tags[c]}});
                gmsh::model::addPhysicalGroup(1, curves, crack_tags[c]);
                gmsh::model::setPhysicalName(1, crack_tags[c], domain.cracks[c].name);
              }
          }

        // Tip points (size field) and crack ends on the boundary (opened).
        std::vector<double> tip_points;
        for (std::size_t c = 0; c < domain.cracks.size(); ++c)
          {
            gmsh::vectorpair curves, ends;
            for (const int curve : crack_curves[c])
              curves.emplace_back(1, curve);
            gmsh::model::getBoundary(curves, ends, true, false, false);
            std::vector<int> open_points;
            for (const auto &[dim, tag] : ends)
              {
                const Point2 p      = point_coordinates(tag);
                bool         is_tip = false;
                for (const Point2 &tip : domain.cracks[c].tips)
                  is_tip = is_tip || (p - tip).norm() <= tolerance;
                if (is_tip)
                  tip_points.push_back(tag);
                else
                  open_points.push_back(tag);
              }
            if (!open_points.empty())
              open_groups[c] = gmsh::model::addPhysicalGroup(0, open_points);
          }

        gmsh::option::setNumber("Mesh.MeshSizeExtendFromBoundary", 0);
        gmsh::option::setNumber("Mesh.MeshSizeFromPoints", 0);
        gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 0);
        gmsh::option::setNumber("Mesh.MeshSizeMax", 2. * options.element_size);
        if (!tip_points.empty())
          {
            const int distance = gmsh::model::mesh::field::add("Distance");
            gmsh::model::mesh::field::setNumbers(distance, "PointsList", tip_points);
            std::vector<double> curves;
            double              longest = 0.;
            for (std::size_t p = 0; p < options.paths.size(); ++p)
              {
                curves.insert(curves.end(), path_curves[p].begin(), path_curves[p].end());
                for (std::size_t k = 1; k < options.paths[p].size(); ++k)
                  longest = std::max(longest, (options.paths[p][k] - options.paths[p][k - 1]).norm());
              }
            if (!curves.empty())
              {
                // The distance to a curve is sampled at NumPointsPerCurve points:
                // four per tip element along the longest path segment.
                gmsh::model::mesh::field::setNumbers(distance, "CurvesList", curves);
                gmsh::model::mesh::field::setNumber(
                  distance, "NumPointsPerCurve",
                  std::ceil(4. * longest / options.tip_element_size) + 1.);
              }
            const int threshold = gmsh::model::mesh::field::add("Threshold");
            gmsh::model::mesh::field::setNumber(threshold, "InField", distance);
            gmsh::model::mesh::field::setNumber(threshold, "SizeMin", 2. * options.tip_element_size);
            gmsh::model::mesh::field::setNumber(threshold, "SizeMax", 2. * options.element_size);
            gmsh::model::mesh::field::setNumber(threshold, "DistMin", options.refinement_radius);
            gmsh::model::mesh::field::setNumber(
              threshold, "DistMax",
              options.refinement_radius +
                (options.element_size - options.tip_element_size) / 0.25);
            gmsh::model::mesh::field::setAsBackgroundMesh(threshold);
          }
        gmsh::option::setNumber("Mesh.Algorithm", 6);
        gmsh::option::setNumber("Mesh.RecombineAll", 1);
        gmsh::option::setNumber("Mesh.SubdivisionAlgorithm", 1);
      });
      gmsh_call("mesh", file, [&] { gmsh::model::mesh::generate(2); });

      // Open the cracks.
      for (std::size_t c = 0; c < domain.cracks.size(); ++c)
        gmsh_call("open the crack '" + domain.cracks[c].name + "' of", file, [&] {
          gmsh::vectorpair before, after;
          gmsh::model::getEntities(before, 1);
          gmsh::plugin::setNumber("Crack", "Dimension", 1);
          gmsh::plugin::setNumber("Crack", "PhysicalGroup", crack_tags[c]);
          gmsh::plugin::setNumber("Crack", "OpenBoundaryPhysicalGroup", open_groups[c]);
          gmsh::plugin::setNumber("Crack", "NormalX", 0);
          gmsh::plugin::setNumber("Crack", "NormalY", 0);
          gmsh::plugin::setNumber("Crack", "NormalZ", 1);
          gmsh::plugin::run("Crack");
          gmsh::model::getEntities(after, 1);
          std::set<int> old_curves;
          for (const auto &[dim, tag] : before)
            old_curves.insert(tag);
          std::vector<int> new_curves;
          for (const auto &[dim, tag] : after)
            if (!old_curves.count(tag))
              new_curves.push_back(tag);
          require(!new_curves.empty(), "gmsh could not open crack '" + domain.cracks[c].name +
                                         "' of '" + file + "' (Plugin(Crack) made no new lip)");
          lip_to_crack[gmsh::model::addPhysicalGroup(1, new_curves)] = crack_tags[c];
        });

      gmsh_call("write the FEM mesh of", file, [&] {
        gmsh::vectorpair groups, points;
        gmsh::model::getPhysicalGroups(groups);
        for (const auto &[dim, tag] : groups)
          if (dim == 0)
            points.emplace_back(dim, tag);
        if (!points.empty())
          gmsh::model::removePhysicalGroups(points);
        gmsh::option::setNumber("Mesh.MshFileVersion", 2.2);
        gmsh::option::setNumber("Mesh.Binary", 0);
        gmsh::option::setNumber("Mesh.SaveAll", 0);
        gmsh::write(msh_path.string());
      });
    }

    triangulation.clear();
    try
      {
        std::ifstream in(msh_path);
        require(in.good(), "cannot read back the FEM mesh written by gmsh for '" + file + "'");
        dealii::GridIn<2> grid_in;
        grid_in.attach_triangulation(triangulation);
        grid_in.read_msh(in);
      }
    catch (const Error &)
      {
        throw;
      }
    catch (const std::exception &e)
      {
        triangulation.clear();
        throw Error("deal.II cannot read the FEM mesh of '" + file +
                    "' (is every crack opened?): " + one_line(e.what()));
      }
    require(triangulation.n_active_cells() > 0, "the FEM mesh of '" + file + "' has no cells");

    // Both lips of a crack under the crack's id; check that each crack is open.
    std::map<dealii::types::boundary_id, double> length_on_id;
    for (const auto &cell : triangulation.active_cell_iterators())
      for (const unsigned int f : cell->face_indices())
        if (cell->face(f)->at_boundary())
          {
            const auto face = cell->face(f);
            const auto lip  = lip_to_crack.find(face->boundary_id());
            if (lip != lip_to_crack.end())
              face->set_boundary_id(static_cast<dealii::types::boundary_id>(lip->second));
            length_on_id[face->boundary_id()] += face->measure();
          }
    boundary_ids.clear();
    for (const auto &[tag, name] : curve_names)
      if (!name.empty())
        boundary_ids[name] = static_cast<dealii::types::boundary_id>(tag);

    // The faces of the running paths: crack faces with both ends on a path.
    if (!options.paths.empty())
      {
        require(!boundary_ids.count(path_boundary_name),
                "'" + file + "' names a curve '" + path_boundary_name +
                  "', the name of the running paths' faces in the FEM mesh");
        dealii::types::boundary_id path_id = 0;
        for (const auto &[id, length] : length_on_id)
          path_id = std::max<dealii::types::boundary_id>(path_id, id + 1);
        std::set<dealii::types::boundary_id> crack_ids;
        for (const auto &crack : domain.cracks)
          crack_ids.insert(boundary_ids.at(crack.name));
        double on_paths = 0., expected = 0.;
        for (const auto &path : options.paths)
          expected += 2. * polyline_length(path);
        for (const auto &cell : triangulation.active_cell_iterators())
          for (const unsigned int f : cell->face_indices())
            if (cell->face(f)->at_boundary() && crack_ids.count(cell->face(f)->boundary_id()))
              {
                const auto   face = cell->face(f);
                const Point2 a{face->vertex(0)[0], face->vertex(0)[1]};
                const Point2 b{face->vertex(1)[0], face->vertex(1)[1]};
                for (const auto &path : options.paths)
                  if (distance_to_polyline(a, path) <= tolerance &&
                      distance_to_polyline(b, path) <= tolerance)
                    {
                      face->set_boundary_id(path_id);
                      on_paths += face->measure();
                      break;
                    }
              }
        std::ostringstream message;
        message << "gmsh could not open the running paths of '" << file << "': their lips have length "
                << on_paths << " m, expected " << expected << " m";
        require(std::abs(on_paths - expected) <= 1e-6 * expected, message.str());
        boundary_ids[path_boundary_name] = path_id;
      }
    for (const auto &crack : domain.cracks)
      {
        const double length = polyline_length(crack.vertices);
        const auto   id     = boundary_ids.at(crack.name);
        // The lips must be boundary faces on the crack line, of total length 2 L.
        double on_line = 0.;
        for (const auto &cell : triangulation.active_cell_iterators())
          for (const unsigned int f : cell->face_indices())
            if (cell->face(f)->at_boundary() && cell->face(f)->boundary_id() == id)
              {
                const auto   face = cell->face(f);
                const Point2 a{face->vertex(0)[0], face->vertex(0)[1]};
                const Point2 b{face->vertex(1)[0], face->vertex(1)[1]};
                if (distance_to_polyline(a, crack.vertices) <= tolerance &&
                    distance_to_polyline(b, crack.vertices) <= tolerance)
                  on_line += face->measure();
              }
        std::ostringstream message;
        message << "gmsh could not open crack '" << crack.name << "' of '" << file
                << "': its lips have length " << on_line << " m, expected 2 x " << length << " m";
        require(std::abs(on_line - 2. * length) <= 1e-6 * length, message.str());
      }
    return domain;
  }
} // namespace peridsif::fem
