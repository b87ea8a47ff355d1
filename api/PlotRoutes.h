#pragma once
/// The picture routes: GET /api/v1/assembly-checks/{id}/plot.svg and
/// GET /api/v1/scans/{id}/faces/{face}/plot.svg (api/Plot.h draws them).

#include "storage/Store.h"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

namespace httplib {
struct Request;
struct Response;
}  // namespace httplib

namespace towerscan::api {

inline constexpr const char* kSvgContentType = "image/svg+xml; charset=utf-8";

/// A finished check's document (checkJson()) and picture (checkPlotSvg()).
struct CheckPicture {
  storage::CheckRow check;
  nlohmann::json document;
  std::string svg;
};

/// The picture of check {id}; throws 404 for no check, and while it is pending or failed
/// answers `res` with the 409 problem+json and returns nullopt (plot.svg and report.pdf).
[[nodiscard]] std::optional<CheckPicture> finishedCheckPicture(const httplib::Request& req,
                                                               httplib::Response& res,
                                                               storage::Store& store);

/// The check's picture; 404 for no check, 409 problem+json while it is pending or failed
/// (GET /assembly-checks/{id} then gives its state document).
void checkPlot(const httplib::Request& req, httplib::Response& res, storage::Store& store);

/// One end face's picture; 404 for no scan or no such face, 409 while not analysed.
void facePlot(const httplib::Request& req, httplib::Response& res, storage::Store& store);

}  // namespace towerscan::api
