#include "optref/optimal_map.hpp"

#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <new>
#include <optional>
#include <sstream>
#include <thread>
#include <type_traits>

#include <nlohmann/json.hpp>

namespace ev4wd::optref {

static_assert(std::is_trivially_copyable_v<MapPoint>, "MapPoint is written into shared memory by worker processes");

double GridAxis::value(int i) const {
  return count > 1 ? min + (max - min) * i / (count - 1) : min;
}

std::size_t MapGrid::size() const {
  return static_cast<std::size_t>(speed_m_s.count) * static_cast<std::size_t>(fx_n.count) *
         static_cast<std::size_t>(mz_nm.count);
}

std::size_t MapGrid::index(int i_speed, int i_fx, int i_mz) const {
  return (static_cast<std::size_t>(i_speed) * static_cast<std::size_t>(fx_n.count) + static_cast<std::size_t>(i_fx)) *
             static_cast<std::size_t>(mz_nm.count) +
         static_cast<std::size_t>(i_mz);
}

void MapGrid::validate() const {
  for (const auto& [name, a] :
       {std::pair<const char*, const GridAxis&>{"speed", speed_m_s}, {"fx", fx_n}, {"mz", mz_nm}}) {
    const bool ok = std::isfinite(a.min) && std::isfinite(a.max) && a.count >= 1 && a.count <= 100000 &&
                    (a.count == 1 ? a.max == a.min : a.max > a.min);
    if (!ok) {
      throw std::invalid_argument(std::string("optref: bad grid axis ") + name +
                                  " (need count >= 1, max > min, or max == min for count 1)");
    }
  }
  if (speed_m_s.min < 0.0) {
    throw std::invalid_argument("optref: grid speeds must be >= 0");
  }
}

namespace {

/// Progress bar on stderr, drawn only if stderr is a terminal, at most every 100 ms.
class ProgressBar {
 public:
  ProgressBar(bool enabled, std::size_t total) : enabled_(enabled && ::isatty(STDERR_FILENO) != 0), total_(total) {}
  void update(std::size_t done, bool force = false) {
    if (!enabled_) {
      return;
    }
    const auto now = std::chrono::steady_clock::now();
    if (!force && now - last_ < std::chrono::milliseconds(100)) {
      return;
    }
    last_ = now;
    constexpr int kWidth = 40;
    const double frac = total_ > 0 ? static_cast<double>(done) / static_cast<double>(total_) : 1.0;
    const int filled = static_cast<int>(frac * kWidth);
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    std::fprintf(stderr, "\r[%s%s] %zu/%zu %5.1f%% %6.1f s", std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(kWidth - filled), '.').c_str(), done, total_, 100.0 * frac,
                 elapsed);
    std::fflush(stderr);
  }
  void finish(std::size_t done) {
    if (enabled_) {
      update(done, true);
      std::fputc('\n', stderr);
    }
  }

 private:
  bool enabled_;
  std::size_t total_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_{};
};

MapPoint to_point(const AllocationSolution& s) {
  MapPoint p;
  p.status = s.status;
  p.ipopt_status = s.ipopt_status;
  p.power_w = s.power_w;
  p.torque_nm = s.torque_nm;
  p.i_dt_a = s.i_dt_a;
  p.i_qt_a = s.i_qt_a;
  return p;
}

/// Solves one line along Fx (fixed speed and Mz): from the Fx nearest zero outwards, warm-started.
void solve_line(AllocationSolver& solver, const VehicleSetup& vehicle, const MapGrid& g, int i_speed, int i_mz,
                MapPoint* points, std::atomic<std::uint64_t>& done) {
  int i_zero = 0;
  for (int i = 1; i < g.fx_n.count; ++i) {
    if (std::abs(g.fx_n.value(i)) < std::abs(g.fx_n.value(i_zero))) {
      i_zero = i;
    }
  }
  std::optional<Currents> centre;
  for (const int dir : {+1, -1}) {
    std::optional<Currents> start = dir > 0 ? std::nullopt : centre;
    for (int i = dir > 0 ? i_zero : i_zero - 1; i >= 0 && i < g.fx_n.count; i += dir) {
      const Demand d{g.speed_m_s.value(i_speed), g.fx_n.value(i), g.mz_nm.value(i_mz)};
      const AllocationSolution s = solver.solve(make_problem(vehicle, d), start);
      points[g.index(i_speed, i, i_mz)] = to_point(s);
      start = is_solved(s.status) ? std::optional<Currents>(s.x) : std::nullopt;
      if (i == i_zero) {
        centre = start;
      }
      done.fetch_add(1, std::memory_order_relaxed);
    }
  }
}

struct SharedHeader {
  std::atomic<std::uint64_t> done{0};
  std::atomic<int> failures{0};
};

}  // namespace

OptimalMap build_map(const VehicleSetup& vehicle, const MapGrid& grid, std::string fingerprint,
                     const MapBuildOptions& options) {
  grid.validate();
  (void)make_problem(vehicle, Demand{grid.speed_m_s.min, 0.0, 0.0});  // bad vehicle data fails here, not in a worker
  if (options.workers < 1) {
    throw std::invalid_argument("optref: workers must be >= 1");
  }
  OptimalMap map;
  map.fingerprint = std::move(fingerprint);
  map.grid = grid;
  map.solver = options.solver;
  const std::size_t n = grid.size();
  const int lines = grid.speed_m_s.count * grid.mz_nm.count;
  ProgressBar bar(options.progress, n);

  if (options.workers == 1) {
    map.points.resize(n);
    AllocationSolver solver(options.solver);
    std::atomic<std::uint64_t> done{0};
    for (int l = 0; l < lines; ++l) {
      solve_line(solver, vehicle, grid, l / grid.mz_nm.count, l % grid.mz_nm.count, map.points.data(), done);
      bar.update(done.load());
    }
    bar.finish(done.load());
    return map;
  }

  // Shared anonymous mapping: header, then the points. Children write disjoint points and exit.
  const std::size_t header_bytes =
      (sizeof(SharedHeader) + alignof(MapPoint) - 1) / alignof(MapPoint) * alignof(MapPoint);
  const std::size_t bytes = header_bytes + n * sizeof(MapPoint);
  void* mem = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (mem == MAP_FAILED) {
    throw std::runtime_error("optref: mmap of the shared result buffer failed");
  }
  auto* header = new (mem) SharedHeader();
  auto* points = new (static_cast<char*>(mem) + header_bytes) MapPoint[n];

  std::vector<pid_t> children;
  std::fflush(nullptr);
  for (int w = 0; w < options.workers; ++w) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      int rc = 0;
      try {
        AllocationSolver solver(options.solver);
        for (int l = w; l < lines; l += options.workers) {
          solve_line(solver, vehicle, grid, l / grid.mz_nm.count, l % grid.mz_nm.count, points, header->done);
        }
      } catch (...) {
        header->failures.fetch_add(1);
        rc = 1;
      }
      ::_exit(rc);
    }
    if (pid < 0) {
      header->failures.fetch_add(1);
      break;
    }
    children.push_back(pid);
  }
  std::size_t running = children.size();
  std::vector<bool> reaped(children.size(), false);
  bool child_failed = false;
  while (running > 0) {
    for (std::size_t c = 0; c < children.size(); ++c) {
      if (reaped[c]) {
        continue;
      }
      int wstatus = 0;
      const pid_t r = ::waitpid(children[c], &wstatus, WNOHANG);
      if (r == children[c]) {
        reaped[c] = true;
        --running;
        child_failed = child_failed || !WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0;
      }
    }
    bar.update(header->done.load());
    if (running > 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  bar.finish(header->done.load());
  const bool ok = !child_failed && header->failures.load() == 0 && header->done.load() == n;
  if (ok) {
    map.points.assign(points, points + n);
  }
  header->~SharedHeader();
  ::munmap(mem, bytes);
  if (!ok) {
    throw std::runtime_error("optref: a map worker process failed");
  }
  return map;
}

// ---------------------------------------------------------------------------------------------------------------
// File format (docs/optref.md): line 1 magic and version, line 2 a one-line JSON header, line 3 the CSV column
// names, then one CSV row per grid point in index order.

namespace {

const std::vector<std::string>& columns() {
  static const std::vector<std::string> c = [] {
    std::vector<std::string> v{"i_speed", "i_fx",   "i_mz",         "speed_m_s", "fx_n",
                               "mz_nm",   "status", "ipopt_status", "power_w"};
    for (const char* q : {"torque_nm", "i_dt_a", "i_qt_a"}) {
      for (std::size_t j = 0; j < kWheels; ++j) {
        v.push_back(std::string(q) + "_" + std::to_string(j));
      }
    }
    return v;
  }();
  return c;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i > 0) {
      s += ',';
    }
    s += v[i];
  }
  return s;
}

nlohmann::json axis_json(const GridAxis& a) {
  return {{"min", a.min}, {"max", a.max}, {"count", a.count}};
}

GridAxis axis_from(const nlohmann::json& j) {
  return GridAxis{j.at("min").get<double>(), j.at("max").get<double>(), j.at("count").get<int>()};
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

MapFingerprintMismatch::MapFingerprintMismatch(const std::string& path, const std::string& found_fp,
                                               const std::string& expected_fp)
    : std::runtime_error("optref map " + path + " was built for vehicle parameters '" + found_fp + "', but '" +
                         expected_fp + "' is expected: rebuild the map"),
      found(found_fp),
      expected(expected_fp) {}

void save_map(const OptimalMap& map, const std::filesystem::path& path) {
  if (map.points.size() != map.grid.size()) {
    throw std::invalid_argument("optref: map has " + std::to_string(map.points.size()) + " points, grid needs " +
                                std::to_string(map.grid.size()));
  }
  nlohmann::json h;
  h["format_version"] = kMapFormatVersion;
  h["fingerprint"] = map.fingerprint;
  h["grid"] = {{"speed_m_s", axis_json(map.grid.speed_m_s)},
               {"fx_n", axis_json(map.grid.fx_n)},
               {"mz_nm", axis_json(map.grid.mz_nm)}};
  h["order"] = "speed slowest, fx, mz fastest";
  h["points"] = map.points.size();
  h["columns"] = columns();
  h["wheels"] = {"FL", "FR", "RL", "RR"};
  h["objective"] = "total steady-state motor input power 1.5 sum(u_d i_d + u_q i_q), W";
  h["solver"] = {{"tol", map.solver.tol},
                 {"acceptable_tol", map.solver.acceptable_tol},
                 {"constr_viol_tol", map.solver.constr_viol_tol},
                 {"max_iter", map.solver.max_iter},
                 {"linear_solver", map.solver.linear_solver},
                 {"mu_strategy", map.solver.mu_strategy}};
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) {
      throw std::runtime_error("optref: cannot write " + tmp.string());
    }
    out << kMapMagic << ' ' << kMapFormatVersion << '\n' << h.dump() << '\n' << join(columns()) << '\n';
    const MapGrid& g = map.grid;
    for (int is = 0; is < g.speed_m_s.count; ++is) {
      for (int ifx = 0; ifx < g.fx_n.count; ++ifx) {
        for (int imz = 0; imz < g.mz_nm.count; ++imz) {
          const MapPoint& p = map.at(is, ifx, imz);
          out << is << ',' << ifx << ',' << imz << ',' << num(g.speed_m_s.value(is)) << ',' << num(g.fx_n.value(ifx))
              << ',' << num(g.mz_nm.value(imz)) << ',' << to_string(p.status) << ',' << p.ipopt_status << ','
              << num(p.power_w);
          for (const auto* arr : {&p.torque_nm, &p.i_dt_a, &p.i_qt_a}) {
            for (const double v : *arr) {
              out << ',' << num(v);
            }
          }
          out << '\n';
        }
      }
    }
    out.flush();
    if (!out) {
      throw std::runtime_error("optref: write to " + tmp.string() + " failed");
    }
  }
  std::filesystem::rename(tmp, path);
}

OptimalMap load_map(const std::filesystem::path& path, std::string_view expected_fingerprint) {
  std::ifstream in(path);
  if (!in) {
    throw MapFormatError("optref: cannot open map " + path.string());
  }
  const auto fail = [&path](const std::string& what) {
    return MapFormatError("optref map " + path.string() + ": " + what);
  };
  std::string line;
  if (!std::getline(in, line)) {
    throw fail("empty file");
  }
  std::istringstream magic(line);
  std::string word;
  int version = 0;
  if (!(magic >> word >> version) || word != kMapMagic) {
    throw fail("not an ev4wd optref map (first line '" + line + "')");
  }
  if (version != kMapFormatVersion) {
    throw fail("format version " + std::to_string(version) + " is not supported (this build reads " +
               std::to_string(kMapFormatVersion) + ")");
  }
  OptimalMap map;
  try {
    if (!std::getline(in, line)) {
      throw fail("no header");
    }
    const nlohmann::json h = nlohmann::json::parse(line);
    map.fingerprint = h.at("fingerprint").get<std::string>();
    if (map.fingerprint != expected_fingerprint) {
      throw MapFingerprintMismatch(path.string(), map.fingerprint, std::string(expected_fingerprint));
    }
    const nlohmann::json& g = h.at("grid");
    map.grid = MapGrid{axis_from(g.at("speed_m_s")), axis_from(g.at("fx_n")), axis_from(g.at("mz_nm"))};
    map.grid.validate();
    const nlohmann::json& s = h.at("solver");
    map.solver.tol = s.at("tol").get<double>();
    map.solver.acceptable_tol = s.at("acceptable_tol").get<double>();
    map.solver.constr_viol_tol = s.at("constr_viol_tol").get<double>();
    map.solver.max_iter = s.at("max_iter").get<int>();
    map.solver.linear_solver = s.at("linear_solver").get<std::string>();
    map.solver.mu_strategy = s.at("mu_strategy").get<std::string>();
    if (h.at("points").get<std::size_t>() != map.grid.size()) {
      throw fail("header point count does not match the grid");
    }
  } catch (const nlohmann::json::exception& e) {
    throw fail(std::string("bad JSON header: ") + e.what());
  } catch (const std::invalid_argument& e) {
    throw fail(e.what());
  }
  if (!std::getline(in, line) || line != join(columns())) {
    throw fail("unexpected column names");
  }
  const std::size_t n = map.grid.size();
  map.points.resize(n);
  const std::size_t ncol = columns().size();
  std::size_t k = 0;
  std::vector<std::string> f;
  while (std::getline(in, line)) {
    if (line.empty()) {
      continue;
    }
    if (k >= n) {
      throw fail("more rows than grid points");
    }
    f.clear();
    std::string cell;
    std::istringstream row(line);
    while (std::getline(row, cell, ',')) {
      f.push_back(cell);
    }
    if (f.size() != ncol) {
      throw fail("row " + std::to_string(k) + " has " + std::to_string(f.size()) + " fields");
    }
    const auto to_d = [&](std::size_t i) {
      char* end = nullptr;
      const double v = std::strtod(f[i].c_str(), &end);
      if (end == f[i].c_str() || *end != '\0' || !std::isfinite(v)) {
        throw fail("row " + std::to_string(k) + ": bad number '" + f[i] + "'");
      }
      return v;
    };
    const std::size_t idx =
        map.grid.index(static_cast<int>(to_d(0)), static_cast<int>(to_d(1)), static_cast<int>(to_d(2)));
    if (idx != k) {
      throw fail("row " + std::to_string(k) + " is out of order");
    }
    MapPoint& p = map.points[k];
    const std::optional<SolveStatus> st = solve_status_from_string(f[6]);
    if (!st) {
      throw fail("row " + std::to_string(k) + ": unknown status '" + f[6] + "'");
    }
    p.status = *st;
    p.ipopt_status = static_cast<int>(to_d(7));
    p.power_w = to_d(8);
    for (std::size_t j = 0; j < kWheels; ++j) {
      p.torque_nm[j] = to_d(9 + j);
      p.i_dt_a[j] = to_d(9 + kWheels + j);
      p.i_qt_a[j] = to_d(9 + 2 * kWheels + j);
    }
    ++k;
  }
  if (k != n) {
    throw fail("truncated: " + std::to_string(k) + " of " + std::to_string(n) + " rows");
  }
  return map;
}

// ---------------------------------------------------------------------------------------------------------------

namespace {

struct AxisPos {
  int i0 = 0;
  double frac = 0.0;
  bool outside = false;
};

AxisPos locate(const GridAxis& a, double v) {
  AxisPos p;
  if (a.count == 1) {
    p.outside = std::abs(v - a.min) > 1e-9 * (1.0 + std::abs(a.min));
    return p;
  }
  const double tol = 1e-9 * (a.max - a.min);
  p.outside = v < a.min - tol || v > a.max + tol;
  const double t = std::clamp((v - a.min) / a.step(), 0.0, static_cast<double>(a.count - 1));
  p.i0 = std::min(static_cast<int>(std::floor(t)), a.count - 2);
  p.frac = t - p.i0;
  return p;
}

}  // namespace

MapQuery interpolate(const OptimalMap& map, const Demand& demand) {
  const MapGrid& g = map.grid;
  const AxisPos ps = locate(g.speed_m_s, demand.speed_m_s);
  const AxisPos pf = locate(g.fx_n, demand.fx_n);
  const AxisPos pm = locate(g.mz_nm, demand.mz_nm);
  MapQuery q;
  q.outside_grid = ps.outside || pf.outside || pm.outside;
  double weight_sum = 0.0;
  for (int cs = 0; cs < (g.speed_m_s.count > 1 ? 2 : 1); ++cs) {
    for (int cf = 0; cf < (g.fx_n.count > 1 ? 2 : 1); ++cf) {
      for (int cm = 0; cm < (g.mz_nm.count > 1 ? 2 : 1); ++cm) {
        const MapPoint& p = map.at(ps.i0 + cs, pf.i0 + cf, pm.i0 + cm);
        const double w =
            (cs ? ps.frac : 1.0 - ps.frac) * (cf ? pf.frac : 1.0 - pf.frac) * (cm ? pm.frac : 1.0 - pm.frac);
        if (!is_solved(p.status)) {
          q.near_infeasible = true;
          q.unsolved_weight += w;
          continue;
        }
        weight_sum += w;
        q.power_w += w * p.power_w;
        for (std::size_t j = 0; j < kWheels; ++j) {
          q.torque_nm[j] += w * p.torque_nm[j];
          q.i_dt_a[j] += w * p.i_dt_a[j];
          q.i_qt_a[j] += w * p.i_qt_a[j];
        }
      }
    }
  }
  if (weight_sum <= 1e-12) {
    return MapQuery{false, q.outside_grid, q.near_infeasible, q.unsolved_weight, 0.0, {}, {}, {}};
  }
  q.valid = true;
  q.power_w /= weight_sum;
  for (std::size_t j = 0; j < kWheels; ++j) {
    q.torque_nm[j] /= weight_sum;
    q.i_dt_a[j] /= weight_sum;
    q.i_qt_a[j] /= weight_sum;
  }
  return q;
}

}  // namespace ev4wd::optref
