#pragma once
/// The outbox writes that Store's state changes make inside their own transactions
/// (StoreWebhooks.cpp), so an event is stored exactly when its change commits.

#include "storage/Connection.h"

#include <cstdint>
#include <string_view>

namespace towerscan::storage {

/// Queues `type` ("job.succeeded", "job.failed") for the job's scan's callback URL, else its
/// tower's; nothing when neither has one.
void queueJobEvent(Connection& db, std::int64_t job_id, std::string_view type);

/// Queues check.created for the tower's callback URL, else the upper scan's, else the lower's.
void queueCheckEvent(Connection& db, std::int64_t check_id);

}  // namespace towerscan::storage
