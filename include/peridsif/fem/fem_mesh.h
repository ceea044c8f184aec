#pragma once
/**
 * @file fem_mesh.h
 * The finite element mesh of a cracked plate: the plate's .geo file meshed
 * with gmsh (in-process API) with its crack curves embedded, refined around
 * the crack tips by a gmsh size field, all quadrilaterals, and the cracks
 * OPENED by gmsh's Crack plugin (nodes duplicated along each crack curve, also
 * at a crack end on the boundary), read into a deal.II Triangulation<2> with
 * the MSH stream reader. The Domain (tips, tip directions, named edges) comes
 * from geometry::read_domain() on the same file, so both models see the same
 * geometry.
 */
#include <peridsif/geometry/domain.h>
#include <peridsif/geometry/mesh_reader.h>

#include <deal.II/grid/tria.h>

#include <map>
#include <string>
#include <vector>

namespace peridsif::fem
{
  /// How to mesh a plate for the finite element model.
  struct FemMeshOptions
  {
    /// The .geo file, its DefineConstant overrides and crack groups. Its
    /// mesh_size is ignored: the sizes below replace it (`lc` is set to twice
    /// element_size if the file declares it). A .msh file is not accepted (the
    /// crack must be embedded and opened here).
    geometry::MeshOptions geometry;
    /// Size of the final quadrilaterals away from the tips (m), > 0.
    double element_size = 5e-4;
    /// Size of the final quadrilaterals within refinement_radius of a tip (m),
    /// 0 < tip_element_size <= element_size.
    double tip_element_size = 1e-4;
    /// Radius about each tip meshed at tip_element_size (m), > 0; the size then
    /// grows linearly (slope 0.25) to element_size.
    double refinement_radius = 2e-3;
    /**
     * Paths of running tips (crack growth), one polyline each, its first point
     * a crack tip (m). Each is added to the gmsh model as a chain of straight
     * curves from that tip, embedded in the plate, meshed at tip_element_size
     * within refinement_radius of it (the Distance field covers the path
     * curves and the tips) and opened by Plugin(Crack) together with its crack
     * (the path's last point stays sealed): its nodes come in coincident
     * pairs, to be tied ahead of the tip. Its faces (both lips) get the
     * boundary id boundary_ids["path"]. The .geo file does not know the paths
     * (geometry::read_domain() sees the initial cracks only).
     */
    std::vector<std::vector<Point2>> paths;
  };

  /// The name, in create_cracked_mesh()'s boundary_ids, of the faces of the running paths.
  inline const std::string path_boundary_name = "path";

  /**
   * Mesh the plate of @p options with opened cracks.
   *
   * Steps: geometry::read_domain(options.geometry) (at lc = 2 x element_size,
   * so that a large plate is not meshed at the file's own lc) gives the Domain; then one
   * gmsh session opens the .geo with its overrides and `embed_crack = 1` (or,
   * if the file does not declare embed_crack, embeds the crack curves in the
   * single plate surface through the API), sets a Distance + Threshold size
   * field on the tip points, meshes with frontal-Delaunay + recombination +
   * subdivision into quadrilaterals (gmsh is asked for twice the target sizes,
   * since the subdivision halves every element), runs Plugin(Crack) once per
   * crack group (with OpenBoundaryPhysicalGroup = the crack ends that lie on
   * the boundary), and writes MSH 2.2 for GridIn<2>::read_msh(std::istream&).
   *
   * With options.paths, the paths are added before meshing (see
   * FemMeshOptions::paths); a single plate surface is required, and each path
   * must start at a crack tip and end inside the plate.
   *
   * The crack faces are boundary faces with the crack group's physical tag as
   * boundary id (both lips), listed in @p boundary_ids under the crack's name.
   * After reading, the opening is checked: the boundary faces on each crack
   * must have twice the crack's length.
   *
   * @param[in] options file, overrides and sizes
   * @param[out] triangulation the mesh (cleared first; it must not be in use)
   * @param[out] boundary_ids boundary id of every named physical curve,
   *   boundary edges and cracks
   * @return the Domain of geometry::read_domain()
   * @throws peridsif::Error on invalid sizes, a .msh file, any error of
   *   read_domain(), a gmsh failure, or a crack that gmsh could not open
   */
  geometry::Domain create_cracked_mesh(const FemMeshOptions &options,
                                       dealii::Triangulation<2> &triangulation,
                                       std::map<std::string, dealii::types::boundary_id> &boundary_ids);
} // namespace peridsif::fem
