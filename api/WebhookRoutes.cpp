#include "api/WebhookRoutes.h"

#include "api/HttpSupport.h"
#include "api/Paging.h"

#include <nlohmann/json.hpp>

namespace towerscan::api {

using nlohmann::json;

namespace {

template <typename T>
json orNull(const std::optional<T>& value) {
  return value ? json(*value) : json(nullptr);
}

json deliveryJson(const storage::WebhookDeliveryRow& d) {
  return {{"id", d.delivery_id},
          {"type", d.type},
          {"url", d.url},
          {"tower", orNull(d.tower)},
          {"state", storage::deliveryStateName(d.state)},
          {"attempts", d.attempts},
          {"next_attempt_at",
           d.state == storage::DeliveryState::Pending ? json(d.next_attempt_at) : json(nullptr)},
          {"last_status", orNull(d.last_status)},
          {"last_error", orNull(d.last_error)},
          {"created_at", d.created_at},
          {"finished_at", orNull(d.finished_at)}};
}

}  // namespace

void listWebhookDeliveries(const httplib::Request& req, httplib::Response& res,
                           const httplib::ContentReader&, ApiContext& ctx) {
  std::optional<storage::DeliveryState> state;
  if (const auto text = param(req, "state")) {
    state = storage::parseDeliveryState(*text);
    if (!state) fail(400, "state must be pending, delivering, delivered or failed");
  }
  const PageRequest page = pageRequest(req);
  std::vector<storage::WebhookDeliveryRow> rows =
      ctx.store.webhookDeliveriesPage(state, page.after, page.limit + 1);
  json doc = finishPage(req, "/api/v1/webhook-deliveries", page, rows);
  json deliveries = json::array();
  for (const auto& d : rows) deliveries.push_back(deliveryJson(d));
  doc["webhook_deliveries"] = std::move(deliveries);
  sendJson(res, 200, doc);
}

}  // namespace towerscan::api
