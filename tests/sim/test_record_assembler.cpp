// RecordAssembler: the distributed recorder's step assembly, fed with synthetic samples of a run whose energy
// balance closes by construction (each present wheel puts kWheelInJ in, kCopperJ of it is lost in the motor and the
// rest drives the vehicle; drag, rolling and tire slip take their share; the kinetic energy gains the remainder).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "sim/record_assembler.hpp"

namespace ev4wd {
namespace {

constexpr std::uint64_t kSteps = 200;
constexpr double kTs = 1e-3;
constexpr double kWheelInJ = 10.0;
constexpr double kCopperJ = 1.0;
constexpr double kDragJ = 2.0;
constexpr double kRollingJ = 1.0;
constexpr double kSlipLongJ = 1.0;
constexpr double kKineticStartJ = 1000.0;
constexpr double kVx = 20.0;
constexpr double kVxErr = 0.1;  ///< vx_ref - vx in every step

constexpr std::size_t kRl = 2;

/// The run: which wheel drives (is present) in which step, and what the plant saw.
struct SyntheticRun {
  /// Wheel w drove in step k (its inverter applied torque; the plant integrated it).
  std::function<bool(std::size_t w, std::uint64_t k)> drives = [](std::size_t, std::uint64_t) { return true; };
  std::vector<double> kinetic_after_j;

  SyntheticRun() = default;
  explicit SyntheticRun(std::function<bool(std::size_t, std::uint64_t)> d) : drives(std::move(d)) {}

  double mech_j(std::uint64_t k) const {
    double m = 0.0;
    for (std::size_t w = 0; w < kWheels; ++w) {
      m += drives(w, k) ? kWheelInJ - kCopperJ : 0.0;
    }
    return m;
  }
  double kinetic_after(std::uint64_t k) const {
    double e = kKineticStartJ;
    for (std::uint64_t i = 0; i <= k; ++i) {
      e += mech_j(i) - kDragJ - kRollingJ - kSlipLongJ;
    }
    return e;
  }

  VehicleSample vehicle(std::uint64_t k) const {
    VehicleSample v;
    v.step = k;
    v.vx_m_s = kVx;
    return v;
  }
  DemandSample demand(std::uint64_t k) const {
    DemandSample d;
    d.step = k;
    d.vx_ref_m_s = kVx + kVxErr;
    return d;
  }
  AllocatorSample allocator(std::uint64_t k) const {
    AllocatorSample a;
    a.step = k;
    return a;
  }
  PlantSample plant(std::uint64_t k) const {
    PlantSample p;
    p.step = k;
    p.e_drag_j = kDragJ;
    p.e_rolling_j = kRollingJ;
    p.e_slip_long_j = kSlipLongJ;
    p.kinetic_after_j = kinetic_after(k);
    p.kinetic_start_j = kKineticStartJ;
    return p;
  }
  /// WheelState(k + 1): what wheel w did over step k.
  WheelSample wheel(std::size_t w, std::uint64_t k, std::uint64_t writer) const {
    WheelSample s;
    s.step = k + 1;
    s.wheel = w;
    s.writer = writer;
    s.torque_nm = 50.0;
    s.e_in_j = kWheelInJ;
    s.e_copper_j = kCopperJ;
    s.e_mech_j = kWheelInJ - kCopperJ;
    return s;
  }
};

RecordAssemblerConfig config(std::uint64_t hold = 200) {
  RecordAssemblerConfig c;
  c.steps = kSteps;
  c.ts_s = kTs;
  c.lost_wheel_hold_steps = hold;
  return c;
}

std::uint64_t writer_of(std::size_t w) {
  return 100 + w;
}

void feed_step_parts(RecordAssembler& a, const SyntheticRun& run, std::uint64_t k) {
  a.add(run.vehicle(k));
  a.add(run.demand(k));
  a.add(run.allocator(k));
  a.add(run.plant(k));
}

TEST(RecordAssembler, AWheelThatRejoinsAfterAGapIsRecordedWithoutItInTheGapAndRequiredAgainAfter) {
  // rl's process dies after step 49 (last WheelState 50); a new process (new writer) starts at step 80 and
  // publishes WheelState 81, 82, ...; in between the plant gave rl no torque.
  constexpr std::uint64_t kLastBefore = 49;
  constexpr std::uint64_t kFirstAfter = 80;
  const SyntheticRun run(
      [](std::size_t w, std::uint64_t k) { return w != kRl || k <= kLastBefore || k >= kFirstAfter; });
  for (const std::uint64_t hold : {200U, 5U}) {  // 5: part of the gap is emitted before rl is back
    std::vector<StepRecord> out;
    RecordAssembler a(config(hold), [&](const StepRecord& r, bool) { out.push_back(r); });
    a.set_live_mask(0xF);
    for (std::uint64_t k = 0; k < kSteps; ++k) {
      if (k == kLastBefore + 10) {
        a.set_live_mask(0xF & ~(1U << kRl));  // its lease expired
      }
      if (k == kFirstAfter) {
        a.set_live_mask(0xF);  // the new process's writer is alive
      }
      feed_step_parts(a, run, k);
      for (std::size_t w = 0; w < kWheels; ++w) {
        if (run.drives(w, k)) {
          a.add(run.wheel(w, k, w == kRl && k >= kFirstAfter ? 999 : writer_of(w)));
        }
      }
    }
    a.finish();
    const nlohmann::json j = a.summary(SummaryMeta{});
    const nlohmann::json& rec = j["recorder"];
    EXPECT_EQ(rec["samples_lost"], 0U) << "hold " << hold;
    EXPECT_EQ(rec["steps_complete"], kSteps);
    EXPECT_EQ(rec["steps_incomplete"], 0U);
    EXPECT_EQ(rec["samples_late"], 0U);
    ASSERT_TRUE(rec["wheel_steps_lost"].contains("rl")) << rec.dump();
    EXPECT_EQ(rec["wheel_steps_lost"]["rl"]["steps"], kFirstAfter - kLastBefore - 1);
    EXPECT_EQ(rec["wheel_steps_lost"]["rl"]["first_step"], kLastBefore + 1);
    EXPECT_EQ(rec["wheel_steps_lost"]["rl"]["intervals"], nlohmann::json::parse("[[50, 79]]"));
    EXPECT_FALSE(rec["wheel_steps_lost"].contains("fl"));
    EXPECT_TRUE(rec["energy_balance_closes"].get<bool>());
    EXPECT_TRUE(rec["complete"].get<bool>()) << rec.dump();
    EXPECT_FALSE(j.contains("warning"));
    // Every wheel-step that drove put its energy in: 4 wheels x 200 steps minus rl's 30.
    EXPECT_NEAR(j["energy_kj"].get<double>(), (4.0 * kSteps - 30.0) * kWheelInJ / 1e3, 1e-12);
    ASSERT_EQ(out.size(), kSteps);
    EXPECT_EQ(out[kFirstAfter].torque_nm[kRl], 50.0) << "required again from the step its samples resume";
    EXPECT_EQ(out[kFirstAfter - 1].torque_nm[kRl], 0.0);
  }
}

TEST(RecordAssembler, AStepWithoutItsMotionDemandIsInNoFigureAndTheRecordIsIncomplete) {
  constexpr std::uint64_t kMissing = 10;
  const SyntheticRun run;
  RecordAssembler a(config());
  a.set_live_mask(0xF);
  for (std::uint64_t k = 0; k < kSteps; ++k) {
    a.add(run.vehicle(k));
    if (k != kMissing) {
      a.add(run.demand(k));
    }
    a.add(run.allocator(k));
    a.add(run.plant(k));
    for (std::size_t w = 0; w < kWheels; ++w) {
      a.add(run.wheel(w, k, writer_of(w)));
    }
  }
  a.finish();
  const nlohmann::json j = a.summary(SummaryMeta{});
  // A zero reference for step 10 would be a 72 km/h error; the figures hold the 0.36 km/h of the other steps.
  EXPECT_NEAR(j["tracking_max_abs"]["vx_kmh"].get<double>(), kVxErr * 3.6, 1e-9);
  EXPECT_NEAR(j["tracking_sse"]["vx"].get<double>(), (kSteps - 1) * kVxErr * kVxErr, 1e-9);
  EXPECT_EQ(j["steps"], kSteps) << "the run's length";
  EXPECT_EQ(j["recorder"]["steps_complete"], kSteps - 1);
  EXPECT_EQ(j["recorder"]["steps_incomplete"], 1U);
  EXPECT_EQ(j["recorder"]["samples_lost"], 1U);
  EXPECT_FALSE(j["recorder"]["complete"].get<bool>());
  ASSERT_TRUE(j.contains("warning"));
  // The energies are those of the complete steps, and their balance (kinetic change over them) still closes.
  EXPECT_NEAR(j["energy_kj"].get<double>(), (kSteps - 1) * 4.0 * kWheelInJ / 1e3, 1e-12);
  EXPECT_TRUE(j["recorder"]["energy_balance_closes"].get<bool>());
  EXPECT_LT(j["energy_balance_rel_error"].get<double>(), 1e-12);
}

TEST(RecordAssembler, SamplesForStepsAlreadyEmittedAreCountedAndChangeNoRecord) {
  // fr's lease lapses after step 29 while it goes on driving; the steps are emitted without it (short hold) before
  // its states of steps 30.. arrive.
  constexpr std::size_t kFr = 1;
  constexpr std::uint64_t kLapse = 30;
  constexpr std::uint64_t kBack = 60;
  const SyntheticRun run;
  std::vector<StepRecord> out;
  RecordAssembler a(config(5), [&](const StepRecord& r, bool) { out.push_back(r); });
  a.set_live_mask(0xF);
  for (std::uint64_t k = 0; k < kSteps; ++k) {
    if (k == kLapse) {
      a.set_live_mask(0xF & ~(1U << kFr));
    }
    if (k == kBack) {
      a.set_live_mask(0xF);
      for (std::uint64_t i = kLapse; i < kBack; ++i) {
        a.add(run.wheel(kFr, i, writer_of(kFr)));  // the same writer: what it sent meanwhile
      }
    }
    feed_step_parts(a, run, k);
    if (k == 100) {
      a.add(run.vehicle(k));  // a duplicate, other values: the first one stays
      VehicleSample v = run.vehicle(k);
      v.vx_m_s = -1.0;
      a.add(v);
    }
    for (std::size_t w = 0; w < kWheels; ++w) {
      if (w != kFr || k < kLapse || k >= kBack) {
        a.add(run.wheel(w, k, writer_of(w)));
      }
    }
  }
  a.finish();
  const nlohmann::json j = a.summary(SummaryMeta{});
  ASSERT_TRUE(j["recorder"]["wheel_steps_lost"].contains("fr")) << j["recorder"].dump();
  const std::uint64_t emitted_without_fr = j["recorder"]["wheel_steps_lost"]["fr"]["steps"].get<std::uint64_t>();
  EXPECT_GT(emitted_without_fr, 0U);
  EXPECT_EQ(j["recorder"]["samples_late"], emitted_without_fr) << "one late state per step emitted without fr";
  EXPECT_EQ(j["recorder"]["samples_out_of_order"], 2U);
  EXPECT_FALSE(j["recorder"]["complete"].get<bool>());
  ASSERT_EQ(out.size(), kSteps);
  for (std::uint64_t k = 0; k < kSteps; ++k) {
    EXPECT_EQ(out[k].step, k);
    EXPECT_EQ(out[k].vx_m_s, kVx);
    const bool without_fr = k >= kLapse && k < kLapse + emitted_without_fr;
    EXPECT_EQ(out[k].torque_nm[kFr], without_fr ? 0.0 : 50.0) << "step " << k;
    EXPECT_EQ(out[k].e_in_j, (without_fr ? 3.0 : 4.0) * kWheelInJ) << "step " << k;
  }
}

/// rl's process dies after step kLastState while the plant holds its last torque until the lease expires 50 steps
/// later: it drives, and no state of it says so (the two tests below).
constexpr std::uint64_t kLastState = 49;
void feed_rl_dying_unseen(RecordAssembler& a) {
  const SyntheticRun run([](std::size_t w, std::uint64_t k) { return w != kRl || k <= kLastState + 50; });
  a.set_live_mask(0xF);
  for (std::uint64_t k = 0; k < kSteps; ++k) {
    if (k == kLastState + 50) {
      a.set_live_mask(0xF & ~(1U << kRl));
    }
    feed_step_parts(a, run, k);
    for (std::size_t w = 0; w < kWheels; ++w) {
      if (w != kRl || k <= kLastState) {
        a.add(run.wheel(w, k, writer_of(w)));
      }
    }
  }
  a.finish();
}

TEST(RecordAssembler, ARecordWhoseEnergyBalanceDoesNotCloseIsNotComplete) {
  // rl's process dies after step 49 but the plant holds its last torque until the lease expires 50 steps later:
  // it drove, and no state of it says so. Every part the assembler waited for is there.
  RecordAssembler a(config());
  feed_rl_dying_unseen(a);
  const nlohmann::json j = a.summary(SummaryMeta{});
  EXPECT_EQ(j["recorder"]["samples_lost"], 0U);
  EXPECT_EQ(j["recorder"]["steps_complete"], kSteps);
  ASSERT_TRUE(j["recorder"]["wheel_steps_lost"].contains("rl")) << j["recorder"].dump();
  EXPECT_EQ(j["recorder"]["wheel_steps_lost"]["rl"]["first_step"], kLastState + 1);
  EXPECT_FALSE(j["recorder"]["energy_balance_closes"].get<bool>());
  EXPECT_GT(j["recorder"]["energy_balance_rel_error"].get<double>(), 1e-4);
  EXPECT_FALSE(j["recorder"]["complete"].get<bool>());
  ASSERT_TRUE(j.contains("warning"));
}

TEST(RecordAssembler, TheWarningNamesTheStepsWhereTheBalanceBroke) {
  // As above: rl drove in steps 50..99 with no state of it recorded. With bins of 10 steps, the five bins of
  // steps 50..99 hold the whole residual (rl's 9 J of mechanical work per step); the others none.
  RecordAssemblerConfig c = config();
  c.balance_bin_steps = 10;
  RecordAssembler a(c);
  feed_rl_dying_unseen(a);
  const nlohmann::json j = a.summary(SummaryMeta{});
  const nlohmann::json& worst = j["recorder"]["energy_balance_worst_steps"];
  ASSERT_EQ(worst.size(), RecordAssembler::kWorstBins) << worst;
  constexpr double kBinResidualKj = -10.0 * (kWheelInJ - kCopperJ) / 1e3;  // the kinetic gain no input paid for
  for (const auto& b : worst) {
    EXPECT_GE(b["first_step"].get<std::uint64_t>(), kLastState + 1) << b;
    EXPECT_LE(b["last_step"].get<std::uint64_t>(), kLastState + 50) << b;
    EXPECT_EQ(b["last_step"].get<std::uint64_t>() - b["first_step"].get<std::uint64_t>(), 9U);
    EXPECT_NEAR(b["residual_kj"].get<double>(), kBinResidualKj, 1e-9) << b;
  }
  const std::string w = j["warning"].get<std::string>();
  EXPECT_NE(w.find("the most in steps "), std::string::npos) << w;
}

/// Every part of every step, every wheel alive.
void feed_every_part(RecordAssembler& a, const SyntheticRun& run) {
  a.set_live_mask(0xF);
  for (std::uint64_t k = 0; k < kSteps; ++k) {
    feed_step_parts(a, run, k);
    for (std::size_t w = 0; w < kWheels; ++w) {
      a.add(run.wheel(w, k, writer_of(w)));
    }
  }
}

TEST(RecordAssembler, ACompleteRunHasNoWorstSteps) {
  const SyntheticRun run;
  RecordAssembler a(config());
  feed_every_part(a, run);
  a.finish();
  const nlohmann::json j = a.summary(SummaryMeta{});
  for (const auto& b : j["recorder"]["energy_balance_worst_steps"]) {
    EXPECT_LT(std::abs(b["residual_kj"].get<double>()), 1e-9) << b;
  }
}

TEST(RecordAssembler, ACompleteRunEqualsTheLedgerFedDirectly) {
  const SyntheticRun run;
  Ledger direct(kSteps + 1);
  direct.set_kinetic_start(kKineticStartJ);
  RecordAssembler a(config());
  feed_every_part(a, run);
  EXPECT_TRUE(a.done()) << "emitted without finish()";
  const nlohmann::json j = a.summary(SummaryMeta{});
  EXPECT_TRUE(j["recorder"]["complete"].get<bool>());
  EXPECT_EQ(j["recorder"]["samples_received"], kSteps * 8);
  EXPECT_EQ(j["stored_change_kj"]["kinetic"].get<double>(), (run.kinetic_after(kSteps - 1) - kKineticStartJ) / 1e3);
  EXPECT_EQ(j["recorder"]["wheel_steps_lost"], nlohmann::json::object());
}

}  // namespace
}  // namespace ev4wd
