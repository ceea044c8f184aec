// Builds against the installed library and runs a tiny model: the bond
// kernels' dilatation of a homogeneous stretch must be tr(eps).
#include <peridsif/bonds/bond_list.h>
#include <peridsif/ospd/kernels.h>

#include <cmath>
#include <iostream>

int main()
{
  using namespace peridsif;
  const double        d = 1e-4;
  std::vector<double> x, v, u;
  for (int j = 0; j < 15; ++j)
    for (int i = 0; i < 15; ++i)
      {
        x.push_back((i + 0.5) * d);
        x.push_back((j + 0.5) * d);
        v.push_back(d * d);
        u.push_back(1e-6 * x[x.size() - 2]);
        u.push_back(0.);
      }
  bonds::BondOptions o;
  o.spacing = d;
  o.horizon = 4 * d;
  const auto           b = bonds::build_bonds(x, v, {}, o);
  ospd::ForceEvaluator forces(b, x, ospd::Material(2e11, 0.3, 7800., PlaneCondition::strain));
  std::vector<double>  f;
  forces.evaluate(u, f);
  const double theta = forces.dilatation()[7 * 15 + 7];
  std::cout << "dilatation " << theta << std::endl;
  return std::abs(theta / 1e-6 - 1.) < 1e-10 ? 0 : 1;
}
