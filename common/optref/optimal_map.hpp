// Maps of the optimal allocation over a speed x Fx x Mz grid: building (worker processes, warm-started lines),
// the versioned file format (docs/optref.md), loading with a parameter-fingerprint check, trilinear lookup.
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "optref/allocation_problem.hpp"
#include "optref/allocation_solver.hpp"

namespace ev4wd::optref {

inline constexpr int kMapFormatVersion = 1;
inline constexpr std::string_view kMapMagic = "EV4WD-OPTREF-MAP";

/// count equally spaced values from min to max (count 1: min only, max must equal min).
struct GridAxis {
  double min = 0.0;
  double max = 0.0;
  int count = 1;
  [[nodiscard]] double value(int i) const;
  [[nodiscard]] double step() const { return count > 1 ? (max - min) / (count - 1) : 0.0; }
};

struct MapGrid {
  GridAxis speed_m_s{0.5, 35.0, 24};
  GridAxis fx_n{-1350.0, 1350.0, 55};
  GridAxis mz_nm{-1500.0, 1500.0, 41};
  [[nodiscard]] std::size_t size() const;
  /// Storage order: speed slowest, then Fx, then Mz fastest (C order [speed][fx][mz]).
  [[nodiscard]] std::size_t index(int i_speed, int i_fx, int i_mz) const;
  /// Throws std::invalid_argument: count >= 1, max >= min (== when count is 1), speed >= 0, finite.
  void validate() const;
};

/// One solved grid point. Trivially copyable (the builder's workers write these into shared memory).
struct MapPoint {
  SolveStatus status = SolveStatus::failed;
  int ipopt_status = kIpoptNotRun;
  double power_w = 0.0;
  std::array<double, kWheels> torque_nm{};
  std::array<double, kWheels> i_dt_a{};
  std::array<double, kWheels> i_qt_a{};
};

struct OptimalMap {
  std::string fingerprint;  ///< the vehicle-parameter fingerprint the map was built for
  MapGrid grid;
  SolverSettings solver;         ///< recorded in the header for provenance
  std::vector<MapPoint> points;  ///< grid.size() entries in grid.index() order

  [[nodiscard]] const MapPoint& at(int i_speed, int i_fx, int i_mz) const {
    return points[grid.index(i_speed, i_fx, i_mz)];
  }
};

struct MapBuildOptions {
  int workers = 2;       ///< worker processes (1: in this process)
  bool progress = true;  ///< progress bar on stderr, only if stderr is a terminal
  SolverSettings solver;
};

/// Solves every grid point. Lines along Fx (fixed speed and Mz) are dealt round-robin to the workers; within a
/// line the solve starts at the Fx nearest zero and walks outwards, each point warm-started from its solved
/// neighbour. Workers are forked processes writing into a shared anonymous mapping, because MUMPS (Ipopt's
/// linear solver as shipped by Debian, with Ipopt 3.11 that does not serialise it) is not thread-safe.
[[nodiscard]] OptimalMap build_map(const VehicleSetup& vehicle, const MapGrid& grid, std::string fingerprint,
                                   const MapBuildOptions& options = {});

/// The map file could not be read or is malformed.
class MapFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The map was built for other vehicle parameters.
class MapFingerprintMismatch : public std::runtime_error {
 public:
  MapFingerprintMismatch(const std::string& path, const std::string& found, const std::string& expected);
  std::string found;
  std::string expected;
};

void save_map(const OptimalMap& map, const std::filesystem::path& path);
/// Reads a map; throws MapFingerprintMismatch (naming both fingerprints) if it was built for other parameters,
/// MapFormatError if the file is not a complete version-1 map.
[[nodiscard]] OptimalMap load_map(const std::filesystem::path& path, std::string_view expected_fingerprint);

struct MapQuery {
  bool valid = false;            ///< at least one solved corner carried weight
  bool outside_grid = false;     ///< the query was clamped to the grid
  bool near_infeasible = false;  ///< some corner of the cell is not solved (values use the solved corners only)
  double unsolved_weight = 0.0;  ///< trilinear weight the unsolved corners would have had (0..1)
  double power_w = 0.0;
  std::array<double, kWheels> torque_nm{};
  std::array<double, kWheels> i_dt_a{};
  std::array<double, kWheels> i_qt_a{};
};

/// Trilinear interpolation in the cell containing the demand (clamped to the grid, flagged).
[[nodiscard]] MapQuery interpolate(const OptimalMap& map, const Demand& demand);

}  // namespace ev4wd::optref
