// Acoustic surface materials of the simulated scenes. A scene part carries a material id; the
// echo model looks the material up to decide how much energy a surface sends back to the sonar.
//
// Model (what the numbers mean, used by the beam/echo model):
//   backscatter(theta) = reflectance * [ roughness * cos(theta)
//                                      + (1 - roughness) * exp(-(theta / lobe)^2) ]
// with theta the incidence angle (0 = normal). A rough surface (roughness -> 1) scatters like a
// Lambertian diffuser and returns energy at every angle; a smooth one (roughness -> 0) behaves
// like a mirror: strong return near normal incidence, almost none outside the specular lobe,
// and most energy goes on to a second surface (multipath).
#pragma once

#include <string>

namespace sonarmap::sim {

// Acoustic surface: backscatter at normal incidence and how specular it is.
struct Material {
    std::string name;
    double reflectance;  // fraction of incident energy backscattered at normal incidence (0..1)
    double roughness;    // 0 = mirror-smooth, 1 = fully diffuse (Lambertian)
    double specular_lobe_deg;  // half-width of the specular lobe for the smooth part
};

enum MaterialId : int {
    kLimestone = 0,
    kSand = 1,
    kSteel = 2,
    kWood = 3,
    kConcrete = 4,
    kPvc = 5,
    kRock = 6,
};

// Number of entries in the material table; valid ids are 0 .. MaterialCount() - 1.
int MaterialCount();
// The material of `id`; an id outside the table is a programming error (asserts).
const Material& GetMaterial(int id);

}  // namespace sonarmap::sim
