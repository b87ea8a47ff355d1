#include "api/UploadReplay.h"

#include "api/HttpSupport.h"
#include "storage/Sha256.h"

namespace towerscan::api {

std::string keyReuseProblem(const storage::NewScan& retry,
                            std::optional<engine::ScanFormat> declared,
                            const storage::ScanRow& first) {
  std::string differs;
  const auto check = [&](bool same, const char* what) {
    if (!same) differs += std::string(differs.empty() ? "" : ", ") + what;
  };
  check(retry.tower == first.tower, "tower");
  check(retry.segment == first.segment, "segment");
  check(retry.units == first.units, "units");
  check(!retry.order || retry.order == first.order, "order");
  check(retry.register_method == first.register_method, "register");
  check(retry.design_x == first.design_x, "design_x");
  check(retry.callback_url == first.callback_url, "callback_url");
  check(!declared || engine::formatName(*declared) == first.format, "format");
  return differs;
}

std::string bodySha256(const httplib::Request& req, const httplib::ContentReader& reader,
                       std::uint64_t max_bytes) {
  storage::Sha256 hash;
  std::uint64_t total = 0;
  bool too_large = false;
  const auto receive = [&](const char* data, std::size_t size) {
    total += size;
    if (total > max_bytes) {
      too_large = true;
      return false;
    }
    hash.update(std::string_view(data, size));
    return true;
  };
  bool complete = false;
  if (req.is_multipart_form_data()) {
    int file_parts = 0;
    bool in_first = false;
    complete = reader(
        [&](const httplib::MultipartFormData& part) {
          const bool is_file = part.name == "file" || !part.filename.empty();
          in_first = is_file && ++file_parts == 1;
          return true;
        },
        [&](const char* data, std::size_t size) { return !in_first || receive(data, size); });
  } else {
    complete = reader(receive);
  }
  if (too_large) {
    fail(413, "the upload exceeds the limit of " + std::to_string(max_bytes) + " bytes");
  }
  if (!complete) {
    fail(400, "the repeated upload was interrupted after " + std::to_string(total) + " bytes");
  }
  return hash.hexDigest();
}

void refuseKeyReuse(const std::string& key, const std::string& what) {
  fail(422,
       "Idempotency-Key \"" + key + "\" was first used for an upload with another " + what +
           "; a new upload needs a new key",
       "idempotency-key-reused");
}

}  // namespace towerscan::api
