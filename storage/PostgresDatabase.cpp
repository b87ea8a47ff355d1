#include "storage/PostgresDatabase.h"

#include <libpq-fe.h>

#include <algorithm>
#include <charconv>
#include <vector>

namespace towerscan::storage {
namespace {

// The key of the advisory lock every write transaction takes (ASCII "towrscan").
constexpr const char* kBegin = "BEGIN; SELECT pg_advisory_xact_lock(8390891580184469870)";

std::string trimmed(const char* message) {
  std::string text = message ? message : "unknown error";
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text;
}

// The length of the well-formed UTF-8 sequence at `at`, else how many of its bytes start a
// sequence before the one that breaks it (at least 1).
std::size_t utf8Length(std::string_view text, std::size_t at, bool& valid) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  const unsigned char lead = byte(at);
  valid = true;
  if (lead < 0x80) return 1;
  std::size_t length = 0;
  unsigned char low = 0x80;
  unsigned char high = 0xBF;  // the second byte's range, narrower after some leads
  if (lead >= 0xC2 && lead <= 0xDF) {
    length = 2;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    length = 3;
    if (lead == 0xE0) low = 0xA0;   // overlong
    if (lead == 0xED) high = 0x9F;  // surrogates
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    length = 4;
    if (lead == 0xF0) low = 0x90;   // overlong
    if (lead == 0xF4) high = 0x8F;  // beyond U+10FFFF
  } else {
    valid = false;
    return 1;
  }
  for (std::size_t k = 1; k < length; ++k) {
    const bool in_range = at + k < text.size() && byte(at + k) >= (k == 1 ? low : 0x80) &&
                          byte(at + k) <= (k == 1 ? high : 0xBF);
    if (!in_range) {
      valid = false;
      return k;
    }
  }
  return length;
}

// PostgreSQL's text holds only UTF-8: each ill-formed sequence becomes U+FFFD, as the JSON
// answers show SQLite's raw bytes (nlohmann's replace), so both backends answer the same and
// a look-up by such a name finds nothing on either.
std::string wellFormedUtf8(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t at = 0; at < text.size();) {
    bool valid = true;
    const std::size_t n = utf8Length(text, at, valid);
    if (valid) {
      out.append(text.substr(at, n));
    } else {
      out += "\xEF\xBF\xBD";
    }
    at += n;
  }
  return out;
}

// Frees a PGresult when it goes out of scope.
struct Result {
  explicit Result(PGresult* r) : get(r) {}
  ~Result() { PQclear(get); }
  Result(const Result&) = delete;
  Result& operator=(const Result&) = delete;
  PGresult* get;
};

[[noreturn]] void fail(PGconn* conn, const PGresult* result, const std::string& what) {
  const char* state = result ? PQresultErrorField(result, PG_DIAG_SQLSTATE) : nullptr;
  const char* primary = result ? PQresultErrorField(result, PG_DIAG_MESSAGE_PRIMARY) : nullptr;
  const std::string message = trimmed(primary ? primary : PQerrorMessage(conn));
  const std::string code = state ? state : "";
  DbError::Kind kind = DbError::Kind::Other;
  if (code.starts_with("23")) kind = DbError::Kind::Constraint;
  if (code == "53100") kind = DbError::Kind::Full;
  throw DbError(what + ": " + message, kind);
}

void check(PGconn* conn, const PGresult* result, const std::string& what) {
  const ExecStatusType status = PQresultStatus(result);
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) fail(conn, result, what);
}

void ignoreNotice(void* /*arg*/, const char* /*message*/) {
  // CREATE TABLE IF NOT EXISTS and the like: nothing the service must see.
}

class PostgresCursor final : public Cursor {
 public:
  PostgresCursor(PostgresDatabase& db, std::string_view sql) : db_(db) {
    const PostgresSql translated = postgresParameters(sql);
    name_ = db.preparedName(translated.text);
    const auto n = static_cast<std::size_t>(translated.parameters);
    values_.resize(n);
    formats_.assign(n, 0);
  }

  void bind(int index, std::int64_t value) override { set(index, std::to_string(value), 0); }
  void bind(int index, double value) override {
    // The shortest text that reads back as the same double.
    char buffer[32];
    const auto end = std::to_chars(buffer, buffer + sizeof buffer, value).ptr;
    set(index, std::string(buffer, end), 0);
  }
  void bind(int index, std::string_view text) override { set(index, wellFormedUtf8(text), 0); }
  void bindNull(int index) override { slot(index) = std::nullopt; }
  void bindBlob(int index, std::string_view bytes) override { set(index, std::string(bytes), 1); }

  bool step() override {
    if (!result_) execute();
    if (row_ + 1 < PQntuples(result_->get)) {
      ++row_;
      return true;
    }
    return false;
  }
  void reset() override {
    result_.reset();
    row_ = -1;
    for (auto& value : values_) value.reset();
  }

  [[nodiscard]] bool isNull(int column) const override {
    return PQgetisnull(result_->get, row_, column) != 0;
  }
  [[nodiscard]] std::int64_t integer(int column) const override {
    const std::string_view value = raw(column);
    // A boolean expression reads as 1 or 0, as in SQLite.
    if (value == "t") return 1;
    if (value == "f") return 0;
    std::int64_t out = 0;
    std::from_chars(value.data(), value.data() + value.size(), out);
    return out;
  }
  [[nodiscard]] double real(int column) const override {
    const std::string_view value = raw(column);
    double out = 0.0;
    std::from_chars(value.data(), value.data() + value.size(), out);
    return out;
  }
  [[nodiscard]] std::string text(int column) const override { return std::string(raw(column)); }
  [[nodiscard]] std::string blob(int column) const override {
    if (isNull(column)) return {};
    std::size_t length = 0;
    unsigned char* bytes = PQunescapeBytea(
        reinterpret_cast<const unsigned char*>(PQgetvalue(result_->get, row_, column)), &length);
    if (!bytes) throw DbError("blob: out of memory", DbError::Kind::Other);
    std::string out(reinterpret_cast<const char*>(bytes), length);
    PQfreemem(bytes);
    return out;
  }

 private:
  std::optional<std::string>& slot(int index) {
    if (index < 1 || static_cast<std::size_t>(index) > values_.size()) {
      throw DbError("bind: parameter " + std::to_string(index) + " is not in the statement",
                    DbError::Kind::Other);
    }
    return values_[static_cast<std::size_t>(index - 1)];
  }
  void set(int index, std::string value, int format) {
    slot(index) = std::move(value);
    formats_[static_cast<std::size_t>(index - 1)] = format;
  }

  void execute() {
    std::vector<const char*> pointers;
    std::vector<int> lengths;
    for (const auto& value : values_) {
      pointers.push_back(value ? value->data() : nullptr);
      lengths.push_back(value ? static_cast<int>(value->size()) : 0);
    }
    result_ = std::make_unique<Result>(
        PQexecPrepared(db_.handle(), name_.c_str(), static_cast<int>(values_.size()),
                       pointers.data(), lengths.data(), formats_.data(), 0));
    check(db_.handle(), result_->get, "step");
    // As sqlite3_changes: the rows of the last INSERT, UPDATE or DELETE, not of a SELECT.
    if (std::string_view(PQcmdStatus(result_->get)).starts_with("SELECT")) return;
    const char* changed = PQcmdTuples(result_->get);
    db_.setChanges(changed && *changed ? std::stoi(changed) : 0);
  }

  [[nodiscard]] std::string_view raw(int column) const {
    return {PQgetvalue(result_->get, row_, column),
            static_cast<std::size_t>(PQgetlength(result_->get, row_, column))};
  }

  PostgresDatabase& db_;
  std::string name_;
  std::vector<std::optional<std::string>> values_;
  std::vector<int> formats_;
  std::unique_ptr<Result> result_;
  int row_ = -1;
};

}  // namespace

bool isPostgresUrl(std::string_view url) {
  return url.starts_with("postgresql://") || url.starts_with("postgres://");
}

PostgresSql postgresParameters(std::string_view sql) {
  PostgresSql out;
  out.text.reserve(sql.size() + 16);
  int next = 0;
  for (std::size_t i = 0; i < sql.size(); ++i) {
    const char c = sql[i];
    if (c == '\'' || c == '"') {
      const std::size_t close = sql.find(c, i + 1);
      const std::size_t end = close == std::string_view::npos ? sql.size() : close + 1;
      out.text.append(sql.substr(i, end - i));
      i = end - 1;
      continue;
    }
    if (c != '?') {
      out.text += c;
      continue;
    }
    std::size_t digits = i + 1;
    while (digits < sql.size() && sql[digits] >= '0' && sql[digits] <= '9') ++digits;
    int number = next + 1;
    if (digits > i + 1) std::from_chars(sql.data() + i + 1, sql.data() + digits, number);
    next = std::max(next, number);
    out.text += '$';
    out.text += std::to_string(number);
    out.parameters = std::max(out.parameters, number);
    i = digits - 1;
  }
  return out;
}

PostgresDatabase::PostgresDatabase(const std::string& url) {
  conn_ = PQconnectdb(url.c_str());
  if (!conn_ || PQstatus(conn_) != CONNECTION_OK) {
    const std::string message = trimmed(conn_ ? PQerrorMessage(conn_) : "out of memory");
    PQfinish(conn_);
    throw DbError("cannot connect to the PostgreSQL database: " + message, DbError::Kind::Other);
  }
  PQsetNoticeProcessor(conn_, ignoreNotice, nullptr);
}

PostgresDatabase::~PostgresDatabase() {
  PQfinish(conn_);
}

void PostgresDatabase::exec(const std::string& sql) {
  const Result result(PQexec(conn_, sql.c_str()));
  check(conn_, result.get, "exec");
}

std::unique_ptr<Cursor> PostgresDatabase::prepare(std::string_view sql) {
  return std::make_unique<PostgresCursor>(*this, sql);
}

void PostgresDatabase::begin() {
  exec(kBegin);
}

bool PostgresDatabase::healthy() const {
  return PQstatus(conn_) == CONNECTION_OK && PQtransactionStatus(conn_) == PQTRANS_IDLE;
}

const std::string& PostgresDatabase::preparedName(const std::string& sql) {
  if (const auto it = prepared_.find(sql); it != prepared_.end()) return it->second;
  std::string name = "towerscan_" + std::to_string(prepared_.size() + 1);
  const Result result(PQprepare(conn_, name.c_str(), sql.c_str(), 0, nullptr));
  check(conn_, result.get, "prepare");
  return prepared_.emplace(sql, std::move(name)).first->second;
}

}  // namespace towerscan::storage
