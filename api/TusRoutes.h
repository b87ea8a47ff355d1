#pragma once
/// Resumable uploads by the tus 1.0.0 protocol (core, creation, expiration, termination,
/// checksum) under /api/v1/uploads. The bytes stream to disk (storage/ResumableUploads.h);
/// the finished file becomes a scan as PUT /api/v1/scans makes one (api/UploadReceiver.h).
/// docs/API.md, "Resumable uploads", describes the headers.

#include "api/ApiContext.h"

#include <httplib.h>

namespace towerscan::api {

/// OPTIONS /api/v1/uploads: the versions, extensions, size limit and checksum algorithms.
void tusOptions(const httplib::Request& req, httplib::Response& res,
                const httplib::ContentReader& body, ApiContext& ctx);
/// POST /api/v1/uploads: a new upload of Upload-Length bytes, its Upload-Metadata checked
/// as PUT /scans checks its query; 201 with Location.
void tusCreate(const httplib::Request& req, httplib::Response& res,
               const httplib::ContentReader& body, ApiContext& ctx);
/// HEAD (and GET, with a JSON body) /api/v1/uploads/{id}: Upload-Offset and, once the
/// upload is a scan, a Link to it.
void tusStatus(const httplib::Request& req, httplib::Response& res,
               const httplib::ContentReader& body, ApiContext& ctx);
/// PATCH /api/v1/uploads/{id}: appends the body at Upload-Offset; the last byte makes the
/// scan.
void tusPatch(const httplib::Request& req, httplib::Response& res,
              const httplib::ContentReader& body, ApiContext& ctx);
/// DELETE /api/v1/uploads/{id}: the upload and its bytes are removed.
void tusTerminate(const httplib::Request& req, httplib::Response& res,
                  const httplib::ContentReader& body, ApiContext& ctx);

/// Tus-Resumable on every answer under /api/v1/uploads (the post-routing hook).
void addTusHeaders(const httplib::Request& req, httplib::Response& res);

}  // namespace towerscan::api
