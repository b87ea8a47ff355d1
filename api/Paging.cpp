#include "api/Paging.h"

#include "api/HttpSupport.h"

namespace towerscan::api {

using nlohmann::json;

PageRequest pageRequest(const httplib::Request& req) {
  PageRequest page;
  page.limit = intParam(req, "limit", 50, 1, 500);
  if (const auto cursor = param(req, "cursor")) {
    // The token is the last id of the previous page; clients pass it on unread.
    const bool digits = !cursor->empty() && cursor->size() <= 18 &&
                        cursor->find_first_not_of("0123456789") == std::string::npos;
    if (!digits) failBadCursor();
    page.after = std::stoll(*cursor);
  }
  return page;
}

void failBadCursor() {
  fail(400, "cursor is not one this server gave (take it from links.next)");
}

json pageLinks(const httplib::Request& req, const std::string& path, const PageRequest& page,
               std::optional<storage::Id> next_after) {
  httplib::Params query = req.params;
  const auto link = [&] {
    const std::string text = httplib::detail::params_to_query_str(query);
    return text.empty() ? path : path + "?" + text;
  };
  json links = {{"self", link()}};
  query.erase("cursor");
  if (next_after) {
    query.emplace("cursor", std::to_string(*next_after));
    links["next"] = link();
  } else {
    links["next"] = nullptr;
  }
  return {{"limit", page.limit}, {"links", links}};
}

}  // namespace towerscan::api
