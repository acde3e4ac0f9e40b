// Loads a URDF with legstiff::planning's reader and prints the model's sizes and frames.
//   urdf_info ROBOT.urdf [fixed|planar|spatial]
#include <cstdio>
#include <string>

#include "legstiff/error.hpp"
#include "legstiff/urdf.hpp"

int main(int argc, char** argv) {
  using namespace legstiff;
  if (argc < 2) {
    std::fprintf(stderr, "usage: urdf_info ROBOT.urdf [fixed|planar|spatial]\n");
    return 2;
  }
  const std::string base = argc > 2 ? argv[2] : "spatial";
  const FloatingBase fb = base == "fixed" ? FloatingBase::Fixed : base == "planar" ? FloatingBase::Planar
                                                                                   : FloatingBase::Spatial;
  try {
    const Model m = model_from_urdf(argv[1], fb);
    std::printf("%s: nq %d, nv %d, na %d, %d bodies, %zu frames, mass %.3f kg\n", m.name().c_str(), m.nq(), m.nv(),
                m.na(), m.nbodies(), m.frames().size(), m.total_mass());
  } catch (const Error& e) {
    std::fprintf(stderr, "urdf_info: %s\n", e.what());
    return 2;
  }
  return 0;
}
