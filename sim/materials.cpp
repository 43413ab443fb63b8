#include "sim/materials.hpp"

#include <cassert>

namespace sonarmap::sim {
namespace {

// Why these values (1.2 MHz, wavelength ~1.25 mm, so almost every natural surface is rough on
// the acoustic scale):
// - limestone: karst walls are scalloped and pitted at cm scale -> nearly diffuse; moderate
//   impedance contrast with water -> ~0.3.
// - sand: the most diffuse and the weakest scatterer (porous, low impedance contrast, partly
//   absorbing) -> 0.15, roughness 0.95.
// - steel: huge impedance contrast (almost total reflection) but smooth -> 0.9 at normal
//   incidence inside a narrow ~4 deg lobe; the diffuse part is 1 % (20 dB down), so beyond
//   the lobe a plate echoes only at a few metres: the main multipath source.
// - wood: waterlogged pilings with growth are fairly rough, low contrast -> 0.25, 0.7.
// - concrete: rough cast surface, denser than rock fill -> 0.35, 0.8.
// - PVC: smooth plastic, medium contrast -> 0.5, specular (roughness 0.03).
// - rock: broken rock, rough and a bit harder than limestone -> 0.4, 0.9.
const Material kMaterials[] = {
    {"limestone", 0.30, 0.90, 20.0}, {"sand", 0.15, 0.95, 25.0},     {"steel", 0.90, 0.005, 4.0},
    {"wood", 0.25, 0.70, 12.0},      {"concrete", 0.35, 0.80, 15.0}, {"pvc", 0.50, 0.03, 6.0},
    {"rock", 0.40, 0.90, 20.0},
};

}  // namespace

int MaterialCount() { return static_cast<int>(sizeof(kMaterials) / sizeof(kMaterials[0])); }

const Material& GetMaterial(int id) {
    assert(id >= 0 && id < MaterialCount() && "material id outside the table");
    return kMaterials[id];
}

}  // namespace sonarmap::sim
