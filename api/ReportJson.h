#pragma once
// Until api/Http.cpp (being split by resource) includes service/ReportJson.h itself.
#include "service/ReportJson.h"

namespace towerscan::api {
using service::contourJson;
using service::faceFromJson;
}  // namespace towerscan::api
