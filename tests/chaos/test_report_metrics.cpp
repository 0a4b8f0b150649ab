// ev4wd-chaos report, its readers and metrics on a small synthetic campaign (report_fixture.hpp, no processes): the
// records are read with their bad lines and rows counted; the peaks over a window of the trace; per fault the
// latencies from the moment it was sent (exclusion, liveliness loss, the drive's own report, rejoin), detection +
// reaction and the FTTI margin; a stop of the allocator and a kill of the plant judged by the wheels' safe state and
// zero torque; the campaign's totals and distributions. Expected values are the fixture's times, named.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <optional>
#include <string>

#include "report_fixture.hpp"
#include "report_metrics.hpp"
#include "report_records.hpp"

namespace ev4wd::chaos {
namespace {

namespace fs = std::filesystem;
using ev4wd::testing::FixtureTrace;

constexpr double kDtMs = 1.0;  // the fixture's control period

class ChaosReportMetrics : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = (fs::temp_directory_path() / ("ev4wd-report-metrics-" + std::to_string(::getpid()))).string();
    ev4wd::testing::write_campaign(dir_);
    records_ = new CampaignRecords(read_records(dir_, ReportOptions{}));
    records_->path = LanePath::single(1000.0, 40.0, 3.5);  // y = 0 over the whole trace (x < 120 m)
    report_ = new nlohmann::json(campaign_metrics(*records_, ReportOptions{}));
  }
  static void TearDownTestSuite() {
    delete report_;
    delete records_;
    fs::remove_all(dir_);
  }
  static const nlohmann::json& fault(std::size_t i) { return (*report_)["faults"][i]; }
  static double ms(const nlohmann::json& f, const char* key) {
    EXPECT_TRUE(f[key].is_number()) << key << ": " << f.dump(1);
    return f[key].is_number() ? f[key].get<double>() : std::nan("");
  }

  static std::string dir_;
  static CampaignRecords* records_;
  static nlohmann::json* report_;
};
std::string ChaosReportMetrics::dir_;
CampaignRecords* ChaosReportMetrics::records_ = nullptr;
nlohmann::json* ChaosReportMetrics::report_ = nullptr;

TEST_F(ChaosReportMetrics, RecordsAreReadWithTheirBadLinesAndRowsCounted) {
  EXPECT_EQ(records_->log.bad_lines, 1U);
  EXPECT_EQ(records_->trace.bad_rows, 1U);
  EXPECT_EQ(records_->trace.rows, FixtureTrace::kRows);
  EXPECT_TRUE(records_->have_summary);
  EXPECT_EQ(records_->run_dir, dir_ + "/run");
  EXPECT_DOUBLE_EQ(records_->dt_s, 1e-3);
  EXPECT_THROW(static_cast<void>(read_records(dir_ + "/run", ReportOptions{})), std::runtime_error);
}

TEST_F(ChaosReportMetrics, PeaksOverAWindowOfTheTrace) {
  const TraceView tv = view_trace(records_->trace, records_->path);
  ASSERT_TRUE(tv.ok);
  // [1.5, 1.7): the 100 disturbed rows and 100 quiet ones
  const Peaks p = peaks(tv, 1.5, 1.7);
  EXPECT_NEAR(p.yaw_err, 0.02, 1e-12);
  EXPECT_NEAR(p.speed_err_kmh, 3.6, 1e-9);
  EXPECT_DOUBLE_EQ(p.fx_un, 300.0);
  EXPECT_DOUBLE_EQ(p.mz_un, 40.0);
  EXPECT_NEAR(p.lat_dev, 0.05, 1e-12);
  EXPECT_NEAR(p.fx_un_mean, 150.0, 1e-9);
  EXPECT_NEAR(p.mz_un_mean, 20.0, 1e-9);
  EXPECT_NEAR(p.speed_err_mean_kmh, 1.8, 1e-9);
  // without a path, no lateral deviation; an empty window, nothing
  const std::optional<LanePath> none;
  EXPECT_TRUE(std::isnan(peaks(view_trace(records_->trace, none), 1.5, 1.7).lat_dev));
  EXPECT_TRUE(std::isnan(peaks(tv, 10.0, 11.0).yaw_err));
  EXPECT_FALSE(view_trace(Trace{}, none).ok);
}

TEST_F(ChaosReportMetrics, AWheelRestartIsExcludedLostAndTakenBack) {
  constexpr double kExcludedMs = 3.0, kLostMs = 10.0, kRejoinMs = 1850.0 - 1600.0;
  const auto& f = fault(0);
  EXPECT_TRUE(f["detected"].get<bool>());
  EXPECT_FALSE(f["already_excluded"].get<bool>());
  EXPECT_DOUBLE_EQ(ms(f, "exclusion_ms"), kExcludedMs);
  EXPECT_DOUBLE_EQ(ms(f, "liveliness_loss_ms"), kLostMs);
  EXPECT_DOUBLE_EQ(ms(f, "rejoin_ms"), kRejoinMs);
  EXPECT_TRUE(f["rejoined"].get<bool>());
  EXPECT_DOUBLE_EQ(ms(f, "detection_reaction_ms"), kExcludedMs + kDtMs);
  EXPECT_DOUBLE_EQ(ms(f, "ftti_margin_ms"), kFttiMs - kExcludedMs - kDtMs);
  // its window: until the next fault (2.5 s), the trace's disturbance inside it
  EXPECT_NEAR(f["window_s"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(ms(f, "peak_yaw_rate_error_rad_s"), 0.02, 1e-12);
  EXPECT_DOUBLE_EQ(ms(f, "peak_fx_unallocated_n"), 300.0);
  EXPECT_NEAR(ms(f, "mean_fx_unallocated_n"), 300.0 * 100 / 1000, 1e-9);
}

TEST_F(ChaosReportMetrics, SelfReportedFaultsAreTimedByTheirReport) {
  const auto& derate = fault(1);
  EXPECT_TRUE(derate["detected"].get<bool>());
  EXPECT_TRUE(derate["exclusion_ms"].is_null()) << "a derated wheel stays in the allocation";
  EXPECT_DOUBLE_EQ(ms(derate, "reported_ms"), 2.0);
  EXPECT_DOUBLE_EQ(ms(derate, "detection_reaction_ms"), 2.0 + kDtMs);
  const auto& lost = fault(2);
  EXPECT_DOUBLE_EQ(ms(lost, "reported_ms"), 1.0);
  EXPECT_DOUBLE_EQ(ms(lost, "exclusion_ms"), 2.0);
  EXPECT_TRUE(lost["liveliness_loss_ms"].is_null()) << "its process lives";
  EXPECT_DOUBLE_EQ(ms(lost, "detection_reaction_ms"), 2.0 + kDtMs);
}

TEST_F(ChaosReportMetrics, AWheelStopIsTimedFromSigcont) {
  const auto& f = fault(3);
  EXPECT_DOUBLE_EQ(ms(f, "exclusion_ms"), 6.0);
  EXPECT_DOUBLE_EQ(ms(f, "liveliness_loss_ms"), 60.0);
  EXPECT_DOUBLE_EQ(ms(f, "rejoin_ms"), 3800.0 - 3700.0);
}

TEST_F(ChaosReportMetrics, AStopOfTheAllocatorIsJudgedByItsStallAndTheWheels) {
  constexpr double kLastStatusMs = 4199.0, kResumeMs = 4350.0;
  const auto& f = fault(4);
  EXPECT_TRUE(f["detected"].get<bool>());
  EXPECT_DOUBLE_EQ(ms(f, "own_stall_ms"), 152.0) << "the longest stall overlapping the stop";
  EXPECT_EQ(f["own_stall_steps"], nlohmann::json::array({4199, 4351}));
  EXPECT_EQ(f["wheels_in_safe_state"], 4);
  EXPECT_NEAR(ms(f, "safe_state_after_last_command_ms"), 4205.0 - kLastStatusMs, 1e-9);
  EXPECT_DOUBLE_EQ(f["command_timeout_ms"].get<double>(), kCommandTimeoutPeriods * kDtMs);
  EXPECT_EQ(f["wheels_at_zero_torque"], 4);
  EXPECT_NEAR(ms(f, "zero_torque_after_last_command_ms"), 4300.0 - kLastStatusMs, 1e-9);
  EXPECT_EQ(f["healthy_wheels_excluded"], 1) << "fr, left out 10 ms after SIGCONT";
  EXPECT_NEAR(ms(f, "full_allocation_after_resume_ms"), 4380.0 - kResumeMs, 1e-9);
}

TEST_F(ChaosReportMetrics, AKillOfThePlantIsJudgedByTheWheelsZeroTorque) {
  const auto& f = fault(5);
  EXPECT_EQ(f["wheels_at_zero_torque"], 4);
  EXPECT_NEAR(ms(f, "zero_torque_after_last_command_ms"), 5203.0 - 4999.0, 1e-9) << "rr, the last";
  EXPECT_NEAR(ms(f, "detection_reaction_ms"), 5203.0 - 4999.0, 1e-9);
  EXPECT_EQ(f["run_fault"], "plant exited");
  EXPECT_FALSE(f.contains("detected")) << "a kill of another service is judged by the run's end";
}

TEST_F(ChaosReportMetrics, TheCampaignsTotals) {
  const nlohmann::json& r = *report_;
  EXPECT_EQ(r["faults_planned"], 7);
  EXPECT_EQ(r["faults_injected"], 6);
  EXPECT_EQ(r["wheel_faults"], 4);
  EXPECT_EQ(r["wheel_faults_detected"], 4);
  EXPECT_EQ(r["restarts_and_stops"], 2);
  EXPECT_EQ(r["rejoined"], 2);
  EXPECT_EQ(r["stops_of_other_services"], 1);
  EXPECT_EQ(r["stops_of_other_services_back_in_full_allocation"], 1);
  EXPECT_EQ(r["healthy_wheels_excluded_by_other_stops"], 1);
  EXPECT_EQ(r["run_fault"], "plant exited");
  EXPECT_EQ(r["random_seed"], 7);
  // growth: only processes observed 1 s or more (pid 101's 800 kB over 0.5 s is not growth)
  EXPECT_EQ(r["rss_growth_kb_max"], 400);
  EXPECT_EQ(r["rss_growth_worst"], "wheel-fl pid 103");
  EXPECT_EQ(r["fd_growth_max"], 3);
  // every step recorded; the bad trace row and the bad log line are incomplete records
  EXPECT_TRUE(r["every_step_recorded"].get<bool>());
  EXPECT_FALSE(r["record_complete"].get<bool>());
  EXPECT_EQ(r["incomplete_records"], 2);
  // before the first fault (0.5 .. 1.5 s): the quiet trace
  EXPECT_NEAR(r["baseline_before_faults"]["peak_yaw_rate_error_rad_s"].get<double>(), 0.001, 1e-12);
  EXPECT_DOUBLE_EQ(r["baseline_before_faults"]["to_s"].get<double>(), 1.5);
  // distributions over the faults that have the figure
  const nlohmann::json& excl = r["distributions"]["exclusion_ms"];
  EXPECT_EQ(excl["n"], 3);
  EXPECT_DOUBLE_EQ(excl["p50"].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(excl["max"].get<double>(), 6.0);
  EXPECT_EQ(r["distributions"]["rejoin_ms"]["n"], 2);
}

}  // namespace
}  // namespace ev4wd::chaos
