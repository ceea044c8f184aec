#pragma once
/**
 * @file mesh_reader.h
 * Reading a plate from gmsh: a .geo file is meshed in-process with the gmsh
 * API (its DefineConstant values overridable), a .msh file is read as is.
 * The mesh, without the crack curves, goes into a deal.II Triangulation<2>
 * through deal.II's MSH stream reader; the Domain (boundary rings, named
 * edges, cracks and tips) is built from that triangulation and from the crack
 * physical groups.
 *
 * Conventions the mesh must follow (the files in meshes/ do):
 * - the plate is a physical surface named "plate";
 * - boundary curves that carry loads or constraints are named physical
 *   curves; each becomes a named edge of the Domain and a boundary id of the
 *   triangulation (the gmsh physical tag);
 * - cracks are physical curves, one polyline each (a chain of curves), not
 *   part of the triangulation that is returned; physical curves named
 *   crack* that are not selected are left out of the mesh and the edges too. A crack end that is meant to
 *   lie on the boundary (an edge crack, a crack from a hole) must be a mesh
 *   vertex of that boundary (share the gmsh point with the boundary curve):
 *   crack ends within 1e-6 times the bounding-box diagonal of the boundary
 *   are boundary ends, all others are tips.
 */
#include <peridsif/geometry/domain.h>

#include <deal.II/grid/tria.h>

#include <map>
#include <string>
#include <vector>

namespace peridsif::geometry
{
  /// What to read and how.
  struct MeshOptions
  {
    /// A .geo file (meshed here with gmsh) or a .msh file (read as is).
    std::string file;
    /**
     * DefineConstant overrides for a .geo file, e.g. {"alpha", 30}. Each name
     * must be declared in a DefineConstant block of the file itself;
     * overrides are an error for a .msh file.
     */
    std::map<std::string, double> constants;
    /// If > 0, overrides the constant `lc` (the mesh size, m) of a .geo file.
    double mesh_size = 0;
    /**
     * Physical curve names of the cracks, in order; empty: every physical
     * curve whose name starts with "crack", sorted by name.
     */
    std::vector<std::string> crack_groups;
  };

  /**
   * Read the domain described by @p options.
   *
   * @param[in] options the file and its overrides.
   * @return the domain: rings (outer counter-clockwise first, holes clockwise),
   *   edges named after the physical curves of the boundary, cracks in the
   *   order of the crack groups with their tips.
   * @throws peridsif::Error with a one-line message on a missing or unreadable
   *   file, an unknown extension, an unknown constant, a gmsh failure, a mesh
   *   without a physical surface "plate" or without 2D elements, an unknown
   *   crack group, or a crack with vertices outside the domain.
   */
  Domain read_domain(const MeshOptions &options);

  /**
   * As read_domain(options), and also return the mesh.
   *
   * @param[in] options the file and its overrides.
   * @param[out] triangulation the plate mesh without the crack curves (cleared
   *   first, so it must not be in use by a DoFHandler). Cell material ids are
   *   the physical surface tags, boundary ids the physical curve tags (faces
   *   on no physical curve get 0).
   * @param[out] boundary_ids the boundary id of each named boundary physical
   *   curve (crack groups excluded).
   * @return the domain, as read_domain(options).
   */
  Domain read_domain(const MeshOptions &options, dealii::Triangulation<2> &triangulation,
                     std::map<std::string, dealii::types::boundary_id> &boundary_ids);
} // namespace peridsif::geometry
