// Configuration of the probabilistic sonar volume (occupancy log-odds + TSDF, beam cones,
// multipath suppression). A plain struct: defaults with units and the reason for each value;
// docs/volume.md derives the sensor model these numbers parameterise.
#pragma once

#include <string>

namespace sonarmap::volume {

// How free space in front of echoes is carved.
enum class CarveMode {
    kNone,    // TSDF band only: only voxels within the truncation band of an echo are touched
    kFine,    // every voxel of the frustum before the echoes gets a miss (voxel level)
    kCoarse,  // 8^3 blocks entirely before every echo covering them get one tile update; voxels
              // near surfaces are carved one by one (the default)
};

struct VolumeConfig {
    double voxel_size_m = 0.10;  // one size for both grids; valid 0.02 .. 0.5 m
    // TSDF truncation: +-3 voxels, and never below 3 range sigmas at 15 m (0.08 m).
    double truncation_voxels = 3.0;
    // Echo noise band: the cone interior is free up to r - band; |d - r| <= band is a hit.
    // 3 sigma of the Sonar 3D-15 range noise at 15 m (0.004 + 0.0015 r = 0.027 m) plus the
    // range quantisation, rounded up to one voxel.
    double noise_band_m = 0.10;

    // Occupancy log-odds (OctoMap: hit 0.7 -> +0.85, miss 0.4 -> -0.41, clamp 0.12 .. 0.97).
    double log_odds_hit = 0.85;
    double log_odds_miss = -0.41;
    double log_odds_no_return = -0.10;  // a pixel with no echo: weak (smooth walls go silent)
    double log_odds_ghost = -0.85;      // a rejected ghost echo at its range: undoes one hit
    double log_odds_min = -2.0;         // clamp (p = 0.12), so a later hit can still win
    double log_odds_max = 3.5;          // clamp (p = 0.97), so ghosts can still be seen through

    // Silence at a surface (docs/volume.md, Eq. 2c): at a voxel that holds TSDF data a silent
    // pixel's evidence is scaled by how squarely its beam meets that surface (the TSDF gradient):
    // in full within silent_full_deg of the normal, not at all beyond silent_none_deg. A smooth
    // floor met at a grazing angle sends the pulse away and returns nothing, so there silence
    // says nothing about it (on `container` such beams carved the floor away over a long dive).
    bool silence_incidence = true;
    // Measured on the four scenes (docs/benchmarks.md, "Volume"): 60 / 80 left the container's
    // floor 81.8 % complete at 1000 scans, 50 / 75 87.4 %, 40 / 70 89.0 % at slightly worse
    // accuracy everywhere; 70 / 85 61.4 %.
    double silent_full_deg = 50.0;
    double silent_none_deg = 75.0;
    // Eq. 2d (docs/volume.md): a voxel within the noise band of the surface its own cone saw
    // takes no miss from an echo of that same surface farther along a neighbouring cone. Cones
    // that meet a floor obliquely report echoes far along it, and those misses carved away
    // floor the sonar had mapped (the pier's whole dive: 94.8 -> 95.6 % complete with it).
    bool spare_surface_band = true;

    // Beam cones: each voxel is seen by every pixel whose beam (Gaussian, FWHM = beam width)
    // covers it within +-cone_span beam widths. false = thin rays (nearest pixel only).
    bool use_cones = true;
    double cone_span = 0.75;  // like the simulator's footprint span: covers 98 % of the energy

    CarveMode carve = CarveMode::kCoarse;

    // TSDF weights (docs/volume.md, Eq. 5): w = g * cos(theta) / (1 + (s_r^2 + s_fp^2) / s_0^2)
    double range_sigma_m = 0.004;        // range noise at 0 m (Sonar 3D-15 datasheet order)
    double range_sigma_per_m = 0.0015;   // growth per metre
    double max_weight = 100.0;           // cap, so the map can still change
    double free_decay = 0.5;             // TSDF weight factor per free update of a free voxel
    double decay_below_log_odds = -1.0;  // voxels below this (p < 0.27) count as free

    // Multipath suppression.
    bool volumetric_multipath = true;   // occupancy gating: see-through views clear ghosts
    bool raycast_validation = true;     // Embree raycast of the current map rejects echoes
    int validation_interval_scans = 5;  // re-mesh the local map for validation this often
    // The validation mesh covers the bounding box of the sonar's frustum (to range_max) grown by
    // this margin, enough for the motion until the next re-mesh (a full 16 m cube around the
    // sonar meshed 3-4x the volume for the same rays).
    double validation_margin_m = 2.0;
    double validation_min_log_odds = 1.5;  // only confidently occupied surfaces reject echoes
    double validation_min_weight = 4.0;
    // Shape prior (volume/shape_prior.hpp): each cylinder fitted to the validation mesh and seen
    // from outside is completed all round in it, so that echoes inside a tank or a pipe, behind
    // the flank no view maps, are rejected (the seabed's mirror image in a steel cylinder).
    // Only while the sonar is outside that cylinder. The map itself is not changed.
    bool validation_cylinders = true;
    double cylinder_tolerance_m = 0.05;  // inlier band about the radius
    double cylinder_min_area_m2 = 2.0;   // mapped surface that must fit it
    double cylinder_min_arc_deg = 90.0;  // arc of it that must be mapped
    double cylinder_max_rms_m = 0.015;   // how well it must fit: a clean, man-made shape

    // Keep each scan (quantised to uint16) so submaps can be re-fused after their poses move.
    bool keep_scans_for_submaps = true;

    int num_threads = 0;  // 0 = the calling TBB arena; > 0 = a private arena of this size

    double TruncationM() const { return truncation_voxels * voxel_size_m; }
    [[nodiscard]] bool IsValid(std::string* why) const;
};

}  // namespace sonarmap::volume
