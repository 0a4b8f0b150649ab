// ev4wd-chaos report, its rendering: the report's JSON (report_metrics.hpp) as markdown (report.md) and as PNG plots
// through gnuplot (the trace with the faults marked, the latencies per fault), as tools/results draws its figures.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "report.hpp"
#include "report_records.hpp"

namespace ev4wd::chaos {

/// Writes dir/report-trace.dat, dir/report-latency.dat and dir/report.gp and runs gnuplot on it (dir/report-trace.png,
/// dir/report-latency.png; its messages in dir/report-gnuplot.log). Returns "" when the plots were drawn, else the
/// note that says why not (no trace; gnuplot missing or failed).
std::string write_plots(const std::string& dir, const CampaignRecords& records, const nlohmann::json& report);

/// The report as markdown, into `path`. `plot_note`: as write_plots returned it ("" with options.plots: the plots
/// are shown).
void write_markdown(const std::string& path, const CampaignRecords& records, const nlohmann::json& report,
                    const ReportOptions& options, const std::string& plot_note);

}  // namespace ev4wd::chaos
