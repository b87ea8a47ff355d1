#pragma once
/// The tower routes: /api/v1/towers, a tower's tolerance, its segments and its assembly checks.

#include "api/ApiContext.h"

#include <httplib.h>

namespace towerscan::api {

/// Every tower with its segment count and links.
void listTowers(const httplib::Request& req, httplib::Response& res,
                const httplib::ContentReader& body, ApiContext& ctx);

/// PUT /api/v1/towers/{tower}: the tolerance of the tower's checks from now on (null: the
/// server's default); creates the tower when it does not exist.
void putTower(const httplib::Request& req, httplib::Response& res,
              const httplib::ContentReader& body, ApiContext& ctx);

/// The tower's segments with their scans; 404 for no tower.
void listSegments(const httplib::Request& req, httplib::Response& res,
                  const httplib::ContentReader& body, ApiContext& ctx);

/// The tower's assembly checks, summarised; 404 for no tower.
void listTowerChecks(const httplib::Request& req, httplib::Response& res,
                     const httplib::ContentReader& body, ApiContext& ctx);

}  // namespace towerscan::api
