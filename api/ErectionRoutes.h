#pragma once
/// A tower's virtual erection over HTTP (issue 18): the document of `towerscan erect --json`
/// from the stored analyses, and its elevation picture.

#include "api/ApiContext.h"
#include "service/Erection.h"

#include <nlohmann/json.hpp>

#include <httplib.h>

namespace towerscan::api {

/// The erection document (api/ErectionJson.h) of a stored tower, each segment with the id
/// and sha256 of the scan used ("scan", "sha256"; null for none).
[[nodiscard]] nlohmann::json storedErectionJson(const service::TowerErection& erection);

/// GET /api/v1/towers/{tower}/erection: 404 for no tower, 409 for fewer than two segments
/// with an order; a missing or unanalysed segment breaks the chain in the document.
void getErection(const httplib::Request& req, httplib::Response& res,
                 const httplib::ContentReader& body, ApiContext& ctx);

/// GET /api/v1/towers/{tower}/erection.svg: the elevation (api/ErectionPlot.h).
void getErectionSvg(const httplib::Request& req, httplib::Response& res,
                    const httplib::ContentReader& body, ApiContext& ctx);

/// GET /api/v1/towers/{tower}/erection/report.pdf: the signed erection report
/// (api/pdf/ReportPdf.h) with the elevation and each segment's scan files; `project` names
/// the project in its title block. Answers as getErection() does otherwise.
void getErectionReport(const httplib::Request& req, httplib::Response& res,
                       const httplib::ContentReader& body, ApiContext& ctx);

}  // namespace towerscan::api
