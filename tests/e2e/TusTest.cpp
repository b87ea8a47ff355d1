// Resumable uploads (tus 1.0.0) against the real `towerscan serve`: the protocol's refusals,
// a finished upload becoming exactly one scan, bytes kept across a dropped connection, a
// restart and a kill -9, expiry and termination. tus-js-client's run is tests/tus.

#include "storage/Sha256.h"
#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <openssl/evp.h>

#include <thread>

namespace towerscan::testing {
namespace {

using nlohmann::json;
const std::string kToken = "tus-token-5e1";
constexpr const char* kUploads = "/api/v1/uploads";
constexpr const char* kOctets = "application/offset+octet-stream";

std::string base64(const std::string& bytes) {
  std::string out(4 * ((bytes.size() + 2) / 3) + 1, '\0');
  const int n = EVP_EncodeBlock(reinterpret_cast<unsigned char*>(out.data()),
                                reinterpret_cast<const unsigned char*>(bytes.data()),
                                static_cast<int>(bytes.size()));
  out.resize(static_cast<std::size_t>(n));
  return out;
}

std::string digest(const EVP_MD* md, const std::string& bytes) {
  unsigned char out[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_Digest(bytes.data(), bytes.size(), out, &length, md, nullptr);
  return std::string(reinterpret_cast<const char*>(out), length);
}

std::string sha256Hex(const std::string& bytes) {
  storage::Sha256 hash;
  hash.update(bytes);
  return hash.hexDigest();
}

std::string metadata(const std::string& tower, const std::string& segment,
                     const std::string& extra = {}) {
  std::string text = "tower " + base64(tower) + ",segment " + base64(segment) + ",units " +
                     base64("mm") + ",filename " + base64("upper.ply");
  return extra.empty() ? text : text + "," + extra;
}

httplib::Headers tus(httplib::Headers extra = {}) {
  extra.emplace("Tus-Resumable", "1.0.0");
  return extra;
}

httplib::Result create(httplib::Client& client, std::uint64_t length, const std::string& meta,
                       httplib::Headers extra = {}) {
  extra.emplace("Upload-Length", std::to_string(length));
  extra.emplace("Upload-Metadata", meta);
  return client.Post(kUploads, tus(std::move(extra)), "", "");
}

// A new upload's path (Location); fails the test unless the creation is a 201.
std::string created(httplib::Client& client, std::uint64_t length, const std::string& meta) {
  auto res = create(client, length, meta);
  EXPECT_TRUE(res);
  if (!res) return {};
  EXPECT_EQ(res->status, 201) << res->body;
  EXPECT_EQ(res->get_header_value("Tus-Resumable"), "1.0.0");
  EXPECT_FALSE(res->get_header_value("Upload-Expires").empty());
  return res->get_header_value("Location");
}

httplib::Result patch(httplib::Client& client, const std::string& path, std::uint64_t offset,
                      const std::string& bytes, httplib::Headers extra = {}) {
  extra.emplace("Upload-Offset", std::to_string(offset));
  return client.Patch(path, tus(std::move(extra)), bytes, kOctets);
}

std::uint64_t headOffset(httplib::Client& client, const std::string& path) {
  auto res = client.Head(path, tus());
  EXPECT_TRUE(res);
  if (!res) return 0;
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(res->get_header_value("Cache-Control"), "no-store");
  return res->get_header_value<std::uint64_t>("Upload-Offset");
}

std::size_t countIn(const std::filesystem::path& dir) {
  if (!std::filesystem::exists(dir)) return 0;
  return static_cast<std::size_t>(std::distance(std::filesystem::directory_iterator(dir),
                                                std::filesystem::directory_iterator()));
}

std::size_t listed(httplib::Client& client, const std::string& what) {
  return body(client.Get("/api/v1/" + what))[what].size();
}

struct TusTest : BackendTest {};

TEST_P(TusTest, OptionsAndVersionRules) {
  ServerProcess server(dir / "data", kToken, {"--max-upload-bytes", "5000000"});
  auto client = server.client();
  auto options = client.Options(kUploads);
  ASSERT_TRUE(options);
  EXPECT_EQ(options->status, 204);
  EXPECT_EQ(options->get_header_value("Tus-Version"), "1.0.0");
  EXPECT_EQ(options->get_header_value("Tus-Extension"), "creation,expiration,termination,checksum");
  EXPECT_EQ(options->get_header_value("Tus-Max-Size"), "5000000");
  EXPECT_EQ(options->get_header_value("Tus-Checksum-Algorithm"), "sha1,sha256");

  // Without the header, or another version: 412 naming the one spoken.
  for (const char* version : {"", "0.2.2"}) {
    httplib::Headers headers{{"Upload-Length", "10"}, {"Upload-Metadata", metadata("T", "S")}};
    if (*version) headers.emplace("Tus-Resumable", version);
    auto res = client.Post(kUploads, headers, "", "");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 412) << version;
    EXPECT_EQ(res->get_header_value("Tus-Version"), "1.0.0");
    EXPECT_EQ(res->get_header_value("Tus-Resumable"), "1.0.0");
  }
  // The token applies, and the refusal still names the protocol.
  auto anonymous = server.anonymousClient();
  auto refused = create(anonymous, 10, metadata("T", "S"));
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 401);
  EXPECT_EQ(refused->get_header_value("Tus-Resumable"), "1.0.0");
  auto head = anonymous.Head("/api/v1/uploads/0123", tus());
  ASSERT_TRUE(head);
  EXPECT_EQ(head->status, 401);
}

TEST_P(TusTest, CreationRefusesBadMetadataBeforeAnyByte) {
  ServerProcess server(dir / "data", kToken,
                       {"--max-upload-bytes", "5000000", "--max-resumable-bytes", "6000000"});
  auto client = server.client();
  const auto expect = [&](httplib::Result res, int status, const std::string& words) {
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, status) << words;
    EXPECT_NE(body(res)["detail"].get<std::string>().find(words), std::string::npos) << res->body;
  };
  expect(client.Post(kUploads, tus({{"Upload-Metadata", metadata("T", "S")}}), "", ""), 400,
         "Upload-Length is required");
  expect(create(client, 0, metadata("T", "S")), 400, "empty");
  expect(create(client, 5000001, metadata("T", "S")), 413, "Tus-Max-Size");
  expect(create(client, 10, "segment " + base64("S") + ",units " + base64("mm")), 400, "tower");
  expect(create(client, 10,
                "tower " + base64("T") + ",segment " + base64("S") + ",units " + base64("inch")),
         400, "units must be mm or m");
  expect(create(client, 10, metadata("T", "S", "order " + base64("x"))), 400, "order");
  expect(create(client, 10, metadata("T", "S", "colour " + base64("red"))), 400, "colour");
  expect(create(client, 10, metadata("T", "S", "format " + base64("doc"))), 400, "format");
  expect(create(client, 10, "tower !!notbase64"), 400, "not base64");
  expect(create(client, 10, metadata("T", "S", "tower " + base64("U"))), 400, "more than once");
  expect(create(client, 10, metadata("T", "S"), {{"Idempotency-Key", "two words"}}), 400,
         "Idempotency-Key");
  expect(
      client.Post(kUploads, tus({{"Upload-Length", "10"}, {"Upload-Metadata", metadata("T", "S")}}),
                  "body", "application/offset+octet-stream"),
      400, "takes no body");
  EXPECT_EQ(countIn(dir / "data" / "resumable"), 0u) << "a refused creation left a record";

  // The total of unfinished uploads is bounded.
  EXPECT_FALSE(created(client, 4000000, metadata("T", "S")).empty());
  auto over = create(client, 4000000, metadata("T", "S2"));
  ASSERT_TRUE(over);
  EXPECT_EQ(over->status, 507);
  EXPECT_EQ(body(over)["type"], "urn:towerscan:problem:uploads-limit");
}

TEST_P(TusTest, PatchRefusalsAndChecksums) {
  ServerProcess server(dir / "data", kToken);
  auto client = server.client();
  const std::string path = created(client, 100, metadata("T", "S"));
  ASSERT_FALSE(path.empty());
  const std::string chunk(40, 'a');

  auto wrong_type = client.Patch(path, tus({{"Upload-Offset", "0"}}), chunk, "text/plain");
  ASSERT_TRUE(wrong_type);
  EXPECT_EQ(wrong_type->status, 415);
  auto no_offset = client.Patch(path, tus(), chunk, kOctets);
  ASSERT_TRUE(no_offset);
  EXPECT_EQ(no_offset->status, 400);
  auto unknown = patch(client, "/api/v1/uploads/00000000000000000000000000000000", 0, chunk);
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->status, 404);
  auto too_long = patch(client, path, 0, std::string(101, 'a'));
  ASSERT_TRUE(too_long);
  EXPECT_EQ(too_long->status, 413);
  auto bad_algorithm = patch(client, path, 0, chunk, {{"Upload-Checksum", "md5 AAAA"}});
  ASSERT_TRUE(bad_algorithm);
  EXPECT_EQ(bad_algorithm->status, 400);

  // A chunk whose checksum does not match is discarded.
  const std::string wrong = "sha1 " + base64(digest(EVP_sha1(), "something else"));
  auto mismatch = patch(client, path, 0, chunk, {{"Upload-Checksum", wrong}});
  ASSERT_TRUE(mismatch);
  EXPECT_EQ(mismatch->status, 460);
  EXPECT_EQ(body(mismatch)["type"], "urn:towerscan:problem:checksum-mismatch");
  EXPECT_EQ(headOffset(client, path), 0u);

  for (const auto* md : {EVP_sha1(), EVP_sha256()}) {
    const std::uint64_t at = headOffset(client, path);
    const std::string name = md == EVP_sha1() ? "sha1 " : "sha256 ";
    auto good =
        patch(client, path, at, chunk, {{"Upload-Checksum", name + base64(digest(md, chunk))}});
    ASSERT_TRUE(good);
    EXPECT_EQ(good->status, 204) << good->body;
    EXPECT_EQ(good->get_header_value<std::uint64_t>("Upload-Offset"), at + chunk.size());
  }
  // A stale offset: 409 naming the one to resume at.
  auto stale = patch(client, path, 40, chunk);
  ASSERT_TRUE(stale);
  EXPECT_EQ(stale->status, 409);
  EXPECT_EQ(stale->get_header_value("Upload-Offset"), "80");
  EXPECT_EQ(body(stale)["type"], "urn:towerscan:problem:upload-offset-mismatch");

  // The last 20 bytes make the 100-byte file, which is no scan: refused, and told so after.
  auto last = patch(client, path, 80, std::string(20, 'a'));
  ASSERT_TRUE(last);
  EXPECT_EQ(last->status, 422) << last->body;
  auto gone = client.Get(path);
  ASSERT_TRUE(gone);
  EXPECT_EQ(gone->status, 410);
  EXPECT_EQ(body(gone)["type"], "urn:towerscan:problem:upload-refused");
  EXPECT_EQ(listed(client, "scans"), 0u);
}

TEST_P(TusTest, AFinishedUploadIsOneScanWithItsSha256) {
  ServerProcess server(dir / "data", kToken);
  auto client = server.client();
  const std::string& file = synthPair().upper_bytes;
  const std::string key = "tus-e2e-key-1";
  auto first = create(client, file.size(), metadata("T9", "S1"), {{"Idempotency-Key", key}});
  ASSERT_TRUE(first);
  ASSERT_EQ(first->status, 201);
  const std::string path = first->get_header_value("Location");
  // The same creation again (its answer lost): the same upload.
  auto again = create(client, file.size(), metadata("T9", "S1"), {{"Idempotency-Key", key}});
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 201);
  EXPECT_EQ(again->get_header_value("Location"), path);
  EXPECT_EQ(again->get_header_value("Idempotent-Replay"), "true");
  auto other = create(client, file.size(), metadata("T9", "S2"), {{"Idempotency-Key", key}});
  ASSERT_TRUE(other);
  EXPECT_EQ(other->status, 422);

  const std::size_t third = file.size() / 3;
  std::uint64_t offset = 0;
  for (const std::size_t size : {third, third, file.size() - 2 * third}) {
    auto res = patch(client, path, offset, file.substr(offset, size));
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 204) << res->body;
    offset += size;
    EXPECT_EQ(res->get_header_value<std::uint64_t>("Upload-Offset"), offset);
  }
  auto status = client.Get(path);
  const json doc = body(status);
  EXPECT_EQ(doc["state"], "stored");
  EXPECT_EQ(doc["offset"], file.size());
  EXPECT_EQ(doc["metadata"]["tower"], "T9");
  const std::int64_t scan_id = doc["scan"]["scan_id"];
  EXPECT_EQ(status->get_header_value("Link"),
            "</api/v1/scans/" + std::to_string(scan_id) + ">; rel=\"scan\", </api/v1/jobs/" +
                std::to_string(doc["scan"]["job_id"].get<std::int64_t>()) + ">; rel=\"job\"");
  const json scan = body(client.Get("/api/v1/scans/" + std::to_string(scan_id)));
  EXPECT_EQ(scan["sha256"], sha256Hex(file));
  EXPECT_EQ(sha256Hex(readFile(dir / "data" / "scans" / (std::to_string(scan_id) + ".ply"))),
            sha256Hex(file));
  EXPECT_EQ(body(client.Get("/api/v1/jobs/" +
                            std::to_string(doc["scan"]["job_id"].get<int>())))["scan_id"],
            scan_id);

  // The last PATCH again, and PUT /scans under the same key and file: the same scan.
  auto repeat = patch(client, path, file.size(), "");
  ASSERT_TRUE(repeat);
  EXPECT_EQ(repeat->status, 204);
  EXPECT_EQ(repeat->get_header_value("Link"), status->get_header_value("Link"));
  auto put = client.Put("/api/v1/scans?tower=T9&segment=S1&units=mm", {{"Idempotency-Key", key}},
                        file, "application/octet-stream");
  ASSERT_TRUE(put);
  EXPECT_EQ(put->status, 202);
  EXPECT_EQ(body(put)["scan_id"], scan_id);
  EXPECT_EQ(listed(client, "scans"), 1u);
  EXPECT_EQ(listed(client, "jobs"), 1u);

  auto removed = client.Delete(path, tus());
  ASSERT_TRUE(removed);
  EXPECT_EQ(removed->status, 204);
  auto head = client.Head(path, tus());
  ASSERT_TRUE(head);
  EXPECT_EQ(head->status, 404);
  EXPECT_EQ(countIn(dir / "data" / "resumable"), 0u);
  EXPECT_EQ(listed(client, "scans"), 1u) << "terminating a finished upload keeps its scan";
}

TEST_P(TusTest, BytesBeforeADroppedConnectionAreKept) {
  ServerProcess server(dir / "data", kToken);
  auto client = server.client();
  const std::string& file = synthPair().upper_bytes;
  const std::string path = created(client, file.size(), metadata("T", "S"));
  ASSERT_FALSE(path.empty());
  const std::size_t sent = file.size() / 2;
  {
    RawConnection raw(server.port());
    ASSERT_TRUE(raw.send("PATCH " + path +
                         " HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer " + kToken +
                         "\r\nTus-Resumable: 1.0.0\r\nUpload-Offset: 0\r\n" +
                         "Content-Type: application/offset+octet-stream\r\nContent-Length: " +
                         std::to_string(file.size()) + "\r\n\r\n" + file.substr(0, sent)));
  }  // closed mid-body
  std::uint64_t offset = 0;
  for (int i = 0; i < 200 && offset < sent; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    offset = headOffset(client, path);
  }
  EXPECT_EQ(offset, sent);

  // With a checksum, a cut chunk cannot be verified: none of it is kept.
  {
    RawConnection raw(server.port());
    ASSERT_TRUE(
        raw.send("PATCH " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer " +
                 kToken + "\r\nTus-Resumable: 1.0.0\r\nUpload-Offset: " + std::to_string(sent) +
                 "\r\nUpload-Checksum: sha256 " + base64(digest(EVP_sha256(), file.substr(sent))) +
                 "\r\nContent-Type: application/offset+octet-stream\r\nContent-Length: " +
                 std::to_string(file.size() - sent) + "\r\n\r\n" + file.substr(sent, 1000)));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  // 423 while the server still holds the cut request, then the offset it had.
  for (int i = 0; i < 100; ++i) {
    auto res = patch(client, path, sent, file.substr(sent));
    ASSERT_TRUE(res);
    if (res->status == 423) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    EXPECT_EQ(res->status, 204) << res->body;
    break;
  }
  EXPECT_EQ(headOffset(client, path), file.size());
  EXPECT_EQ(listed(client, "scans"), 1u);
}

TEST_P(TusTest, PartialUploadsSurviveARestartAndAKill) {
  const std::string& file = synthPair().upper_bytes;
  std::string path;
  const std::size_t half = file.size() / 2;
  {
    ServerProcess server(dir / "data", kToken);
    auto client = server.client();
    path = created(client, file.size(), metadata("T", "S"));
    ASSERT_FALSE(path.empty());
    auto res = patch(client, path, 0, file.substr(0, half / 2));
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 204);
    EXPECT_EQ(server.terminate(), 0);
  }
  {
    ServerProcess server(dir / "data", kToken);
    auto client = server.client();
    EXPECT_EQ(headOffset(client, path), half / 2);
    auto res = patch(client, path, half / 2, file.substr(half / 2, half - half / 2));
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 204);
    server.kill9();
  }
  ServerProcess server(dir / "data", kToken);
  auto client = server.client();
  EXPECT_EQ(headOffset(client, path), half);
  auto res = patch(client, path, half, file.substr(half));
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 204) << res->body;
  const json scan = body(client.Get("/api/v1/scans/1"));
  EXPECT_EQ(scan["sha256"], sha256Hex(file));
  EXPECT_EQ(listed(client, "scans"), 1u);
}

TEST_P(TusTest, PartialUploadsExpireAndAreTerminated) {
  ServerProcess server(dir / "data", kToken, {"--upload-expiry-s", "1"});
  auto client = server.client();
  const std::string expiring = created(client, 1000, metadata("T", "S"));
  ASSERT_FALSE(expiring.empty());
  ASSERT_EQ(patch(client, expiring, 0, std::string(500, 'x'))->status, 204);
  std::this_thread::sleep_for(std::chrono::milliseconds(2100));
  auto head = client.Head(expiring, tus());
  ASSERT_TRUE(head);
  EXPECT_EQ(head->status, 404);
  EXPECT_EQ(countIn(dir / "data" / "resumable"), 0u) << "the expired upload's bytes remain";

  const std::string terminated = created(client, 1000, metadata("T", "S"));
  auto unversioned = client.Delete(terminated);
  ASSERT_TRUE(unversioned);
  EXPECT_EQ(unversioned->status, 412);
  auto removed = client.Delete(terminated, tus());
  ASSERT_TRUE(removed);
  EXPECT_EQ(removed->status, 204);
  auto twice = client.Delete(terminated, tus());
  ASSERT_TRUE(twice);
  EXPECT_EQ(twice->status, 404);
  auto late = patch(client, terminated, 0, "abc");
  ASSERT_TRUE(late);
  EXPECT_EQ(late->status, 404);
  EXPECT_EQ(countIn(dir / "data" / "resumable"), 0u);
}

INSTANTIATE_TEST_SUITE_P(Backends, TusTest, bothBackends(), backendName);

}  // namespace
}  // namespace towerscan::testing
