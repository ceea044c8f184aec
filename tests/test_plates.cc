// The four plates of CASES.md, meshed by gmsh from meshes/*.geo and read
// through deal.II, seeded with particles: the Voronoi volumes add up to the
// plate's area, for the regular and the irregular arrangement.
#include <peridsif/geometry/mesh_reader.h>
#include <peridsif/particles/seeding.h>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace peridsif;

TEST(Plates, VolumesAddUpToTheAreaOfEveryPlate)
{
  // Tolerance 0.1 % (the issue's); the clipped Voronoi cells tile the
  // polygonal plate exactly, so the sum meets it to round-off.
  struct Plate
  {
    const char *file;
    double      spacing;
  };
  for (const Plate plate : {Plate{"inclined_crack.geo", 2e-4}, Plate{"hole_cracks.geo", 2e-4},
                            Plate{"l_plate.geo", 2.5e-4}, Plate{"chen.geo", 2e-4}})
    {
      geometry::MeshOptions mesh;
      mesh.file         = std::string(PERIDSIF_SOURCE_DIR) + "/meshes/" + plate.file;
      const auto domain = geometry::read_domain(mesh);
      for (const auto arrangement :
           {particles::Arrangement::regular, particles::Arrangement::irregular})
        {
          particles::SeedOptions options;
          options.spacing     = plate.spacing;
          options.arrangement = arrangement;
          const auto set      = particles::seed_particles(domain, options);
          long double sum     = 0.;
          for (const double v : set.volume)
            sum += v;
          const double relative = std::abs(double(sum) / domain.area() - 1.);
          std::cout << plate.file
                    << (arrangement == particles::Arrangement::regular ? " regular" : " irregular")
                    << ": " << set.size() << " particles, |sum V / area - 1| = " << relative
                    << std::endl;
          EXPECT_LT(relative, 1e-3) << plate.file;
          EXPECT_GT(set.size(), 1000u);
        }
    }
}
