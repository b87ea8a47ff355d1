#include "api/MetricsHandler.h"

#include "api/HttpSupport.h"
#include "api/Metrics.h"

namespace towerscan::api {

void serveMetrics(const httplib::Request&, httplib::Response& res, const httplib::ContentReader&,
                  ApiContext& ctx) {
  if (!ctx.metrics) fail(404, "this server collects no metrics");
  ScrapeValues values;
  for (std::size_t i = 0; i < values.jobs.size(); ++i) {
    values.jobs[i] = ctx.store.countJobs(static_cast<storage::JobState>(i));
  }
  values.active_uploads = ctx.active_uploads.load();
  res.status = 200;
  res.set_content(ctx.metrics->render(values), std::string(kMetricsContentType));
}

}  // namespace towerscan::api
