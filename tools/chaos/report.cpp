// ev4wd-chaos report: the records read (report_records.hpp), the faults judged and the campaign's totals
// (report_metrics.hpp), the report written (report_render.hpp).
#include "report.hpp"

#include "report_metrics.hpp"
#include "report_records.hpp"
#include "report_render.hpp"
#include "sim/summary.hpp"

namespace ev4wd::chaos {

nlohmann::json make_report(const std::string& dir, const ReportOptions& options) {
  const CampaignRecords records = read_records(dir, options);
  nlohmann::json report = campaign_metrics(records, options);
  const std::string plot_note = options.plots ? write_plots(dir, records, report) : std::string();
  report["plots"] =
      plot_note.empty() ? nlohmann::json::array({"report-trace.png", "report-latency.png"}) : nlohmann::json::array();
  write_json_file(dir + "/report.json", report);
  write_markdown(dir + "/report.md", records, report, options, plot_note);
  return report;
}

}  // namespace ev4wd::chaos
