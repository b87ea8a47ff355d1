openapi: 3.1.0
info:
  title: towerscan
  version: 0.1.0
  summary: Virtual pre-assembly of steel bridge-tower segments from laser scans.
  license:
    name: GPL-3.0-or-later
    identifier: GPL-3.0-or-later
  description: |
    Upload a scan of each segment, poll its job, and fetch the assembly check between
    adjacent segments: the corner-by-corner errors between segment N's upper end face
    and segment N+1's lower end face, in millimetres, in the scans' frame.

    Every error (4xx and 5xx) is `application/problem+json` (RFC 9457); its `type` is one of
    the URIs `urn:towerscan:problem:<name>` that docs/API.md, "Errors", lists. Every response
    carries an `X-Request-Id` header, also written to the server's request log. A query
    parameter an operation does not list, or one given twice, is a 400. HEAD is answered
    wherever GET is, with the same status and headers and no body. Lists are paged by
    `limit` and `cursor`: follow `links.next` until it is null.
    When the server has a token, every route except /healthz and /readyz needs
    `Authorization: Bearer <token>`.
servers:
  - url: http://127.0.0.1:8080
security:
  - bearer: []

paths:
  /healthz:
    get:
      summary: Liveness
      operationId: getHealth
      security: []
      responses:
        "200":
          description: The process answers.
          content:
            application/json:
              schema: {type: object, properties: {status: {const: ok}}}
        "400": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
  /:
    get:
      summary: The dashboard (a static page; it asks for the token and sends it to the API)
      operationId: getDashboard
      description: |
        Towers, segments, scans with their job progress, and each assembly check's picture
        and corner-error table. The page and its assets need no token; every API call the
        page makes sends the token typed into it. Served with an ETag, `Cache-Control:
        no-cache` and a Content-Security-Policy that allows no inline script.
      security: []
      responses:
        "200":
          description: The file.
          headers:
            ETag: {schema: {type: string}}
            Content-Security-Policy: {schema: {type: string}}
          content:
            text/html: {schema: {type: string}}
        "304": {description: Not modified (If-None-Match matched the ETag).}
        "400": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
  /app.js:
    get:
      summary: The dashboard's script
      operationId: getDashboardScript
      security: []
      responses:
        "200":
          description: The file.
          content:
            text/javascript: {schema: {type: string}}
        "304": {description: Not modified.}
        "400": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
  /erection.js:
    get:
      summary: The dashboard's script of a tower's erection
      operationId: getDashboardErectionScript
      security: []
      responses:
        "200":
          description: The file.
          content:
            text/javascript: {schema: {type: string}}
        "304": {description: Not modified.}
        "400": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
  /style.css:
    get:
      summary: The dashboard's style sheet
      operationId: getDashboardStyle
      security: []
      responses:
        "200":
          description: The file.
          content:
            text/css: {schema: {type: string}}
        "304": {description: Not modified.}
        "400": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
  /favicon.svg:
    get:
      summary: The dashboard's icon
      operationId: getDashboardIcon
      security: []
      responses:
        "200":
          description: The file.
          content:
            image/svg+xml: {schema: {type: string}}
        "304": {description: Not modified.}
        "400": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
  /readyz:
    get:
      summary: Readiness (database open, free disk above the threshold)
      operationId: getReadiness
      security: []
      responses:
        "200":
          description: Ready.
          content:
            application/json:
              schema:
                type: object
                properties:
                  status: {const: ready}
                  free_bytes: {type: integer}
        "400": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /metrics:
    get:
      summary: Prometheus metrics (text exposition format 0.0.4)
      operationId: getMetrics
      description: |
        Requests by method, route template and status, request durations, upload bytes,
        jobs by state, queue length, stage durations and process figures; see docs/API.md.
        Needs the bearer token when the server has one.
      responses:
        "200":
          description: The metrics.
          content:
            text/plain; version=0.0.4:
              schema: {type: string}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/version:
    get:
      summary: The server's version
      operationId: getVersion
      responses:
        "200":
          description: The version of `towerscan --version` and of the API.
          content:
            application/json:
              schema:
                type: object
                required: [version, api]
                properties:
                  version: {type: string, example: "0.1.0"}
                  api: {const: v1}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/scans:
    get:
      summary: Scans, oldest first, one page at a time
      operationId: listScans
      parameters:
        - name: tower
          in: query
          schema: {type: string}
        - name: segment
          in: query
          schema: {type: string}
        - name: state
          in: query
          description: The state of the scan's latest job.
          schema: {$ref: "#/components/schemas/JobState"}
        - name: current
          in: query
          description: "true: only the newest scan of each segment; false: only the superseded ones."
          schema: {type: boolean}
        - {$ref: "#/components/parameters/Limit"}
        - {$ref: "#/components/parameters/Cursor"}
      responses:
        "200":
          description: One page.
          content:
            application/json:
              schema:
                type: object
                required: [scans, limit, links]
                properties:
                  scans: {type: array, items: {$ref: "#/components/schemas/Scan"}}
                  limit: {type: integer}
                  links: {$ref: "#/components/schemas/PageLinks"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
    post:
      summary: Upload a segment scan (raw body or multipart/form-data)
      description: |
        The body streams to disk as it arrives (never buffered in memory), is hashed
        (SHA-256) and stored under the data dir by the new scan's id. The format is
        `format`, else the multipart file name's extension, else sniffed from the content;
        a declared format that the content contradicts is refused (422). A job is queued
        to analyse the scan. A multipart upload with several file parts is one scan from
        several stations (in part order, station 1 first); a text part `transform_N` gives
        station N's 4x4 transform (JSON, row-major, translation in the scan's `units`),
        applied after any pose its PTX or E57 file carries. A non-rigid transform is refused
        (422). See docs/API.md, "Multi-station scans".
      operationId: uploadScan
      parameters: &uploadParameters
        - {$ref: "#/components/parameters/Tower"}
        - {$ref: "#/components/parameters/Segment"}
        - {$ref: "#/components/parameters/Units"}
        - {$ref: "#/components/parameters/Order"}
        - {$ref: "#/components/parameters/Format"}
        - {$ref: "#/components/parameters/Register"}
        - {$ref: "#/components/parameters/DesignX"}
        - {$ref: "#/components/parameters/CallbackUrl"}
        - {$ref: "#/components/parameters/IdempotencyKey"}
      requestBody: &uploadBody
        required: true
        content:
          application/octet-stream:
            schema: {type: string, format: binary}
          multipart/form-data:
            schema:
              type: object
              required: [file]
              properties:
                file:
                  description: A station file; repeat the part for every station of the scan.
                  type: string
                  format: binary
              additionalProperties:
                description: transform_N, station N's 4x4 transform as JSON (row-major).
                type: string
      responses: &uploadResponses
        "202":
          description: Stored; the analysis job is queued. A retried Idempotency-Key replays this answer.
          headers:
            Location: {description: The scan, schema: {type: string}}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/UploadAccepted"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403":
          description: Without a token, a Host other than a loopback address (127.x, [::1]) or localhost, or a write from another site's page (Origin, Sec-Fetch-Site).
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "408": {$ref: "#/components/responses/Problem"}
        "411": {$ref: "#/components/responses/Problem"}
        "413": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "422":
          description: Not a scan, or a content that contradicts `format`; an Idempotency-Key reused with another file (SHA-256) or other parameters.
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
        "501":
          description: A Transfer-Encoding other than chunked.
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
        "507": {$ref: "#/components/responses/Problem"}
    put:
      summary: Upload a segment scan (same as POST; `curl -T file`)
      operationId: putScan
      parameters: *uploadParameters
      requestBody: *uploadBody
      responses: *uploadResponses

  /api/v1/uploads:
    options:
      summary: The tus protocol's versions, extensions and limits (resumable uploads)
      operationId: tusOptions
      description: |
        Resumable uploads by the tus 1.0.0 protocol (https://tus.io/protocols/resumable-upload),
        its creation, expiration, termination and checksum extensions. See docs/API.md,
        "Resumable uploads".
      responses:
        "204":
          description: What the server speaks.
          headers:
            Tus-Resumable: {$ref: "#/components/headers/TusResumable"}
            Tus-Version: {description: "1.0.0", schema: {type: string}}
            Tus-Extension: {description: "creation,expiration,termination,checksum", schema: {type: string}}
            Tus-Max-Size: {description: The largest Upload-Length (max_upload_bytes)., schema: {type: integer}}
            Tus-Checksum-Algorithm: {description: "sha1,sha256", schema: {type: string}}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
    post:
      summary: Create a resumable upload (tus creation)
      operationId: createUpload
      description: |
        The upload's parameters are its `Upload-Metadata`: the keys `tower`, `segment`, `units`,
        `order`, `format`, `register` and `design_x` of PUT /api/v1/scans, and `filename`, each
        value base64. They are checked now, as PUT checks its query, so a bad upload is refused
        before a byte is sent; any other key is a 400. The request has no body. An
        `Idempotency-Key` names the upload: the same creation again answers the same `Location`
        (with `Idempotent-Replay: true`), and the finished file is replayed, or refused, as PUT
        replays a key.
      parameters:
        - {$ref: "#/components/parameters/TusResumable"}
        - name: Upload-Length
          in: header
          required: true
          description: The file's size in bytes (1 to Tus-Max-Size).
          schema: {type: integer, minimum: 1}
        - name: Upload-Metadata
          in: header
          required: true
          description: "`key base64,key base64`: tower, segment, units (required); order, format, register, design_x, filename."
          schema: {type: string}
        - {$ref: "#/components/parameters/IdempotencyKey"}
      responses:
        "201":
          description: Created; send the bytes by PATCH to `Location`.
          headers:
            Tus-Resumable: {$ref: "#/components/headers/TusResumable"}
            Location: {description: "The upload: /api/v1/uploads/{id}", schema: {type: string}}
            Upload-Expires: {$ref: "#/components/headers/UploadExpires"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "411": {$ref: "#/components/responses/Problem"}
        "412": {$ref: "#/components/responses/TusVersion"}
        "413": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "422":
          description: The Idempotency-Key was first used with other metadata, length or parameters.
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
        "507": {$ref: "#/components/responses/Problem"}

  /api/v1/uploads/{id}:
    parameters: [{$ref: "#/components/parameters/UploadId"}]
    get:
      summary: A resumable upload's offset and, once stored, its scan (HEAD for tus)
      operationId: getUpload
      description: |
        HEAD is the tus offset request: it needs `Tus-Resumable`, answers the headers alone and
        is never cached. GET also answers the upload as JSON. A whole upload not yet stored as
        a scan (its last PATCH failed) is stored now; once stored, `Link` names the scan and
        its job.
      responses:
        "200":
          description: The upload.
          headers:
            Tus-Resumable: {$ref: "#/components/headers/TusResumable"}
            Upload-Offset: {$ref: "#/components/headers/UploadOffset"}
            Upload-Length: {description: The file's size., schema: {type: integer}}
            Upload-Metadata: {description: The metadata as created., schema: {type: string}}
            Upload-Expires: {$ref: "#/components/headers/UploadExpires"}
            Cache-Control: {description: no-store, schema: {type: string}}
            Link: {$ref: "#/components/headers/UploadLink"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Upload"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "410": {$ref: "#/components/responses/UploadRefused"}
        "412": {$ref: "#/components/responses/TusVersion"}
        "414": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
        "423": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
    patch:
      summary: Append bytes to a resumable upload (tus core, checksum)
      operationId: patchUpload
      description: |
        The body (`application/offset+octet-stream`) is appended at `Upload-Offset`, which must
        be the upload's offset (409 otherwise, naming it). It streams to disk; whatever arrived
        before a dropped connection is kept, so the client resumes after it (HEAD first). With
        `Upload-Checksum` the chunk is kept only whole and matching (460 discards it). The
        PATCH that completes the file stores it as a scan exactly as PUT /api/v1/scans does
        (format check, SHA-256, idempotency, the job queued); its answer's `Link` names the scan
        and the job. A refused file (422) is answered 410 afterwards.
      parameters:
        - {$ref: "#/components/parameters/TusResumable"}
        - name: Upload-Offset
          in: header
          required: true
          schema: {type: integer, minimum: 0}
        - name: Upload-Checksum
          in: header
          description: "`sha1 <base64 digest>` or `sha256 <base64 digest>` of this chunk."
          schema: {type: string}
      requestBody:
        required: true
        content:
          application/offset+octet-stream:
            schema: {type: string, format: binary}
      responses:
        "204":
          description: The bytes are stored; `Upload-Offset` is the new offset.
          headers:
            Tus-Resumable: {$ref: "#/components/headers/TusResumable"}
            Upload-Offset: {$ref: "#/components/headers/UploadOffset"}
            Upload-Expires: {$ref: "#/components/headers/UploadExpires"}
            Link: {$ref: "#/components/headers/UploadLink"}
            Idempotent-Replay: {description: "true when the Idempotency-Key replayed an earlier scan", schema: {type: string}}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "408": {$ref: "#/components/responses/Problem"}
        "409":
          description: Upload-Offset is not the upload's offset (the `Upload-Offset` header names it).
          headers:
            Upload-Offset: {$ref: "#/components/headers/UploadOffset"}
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "410": {$ref: "#/components/responses/UploadRefused"}
        "411": {$ref: "#/components/responses/Problem"}
        "412": {$ref: "#/components/responses/TusVersion"}
        "413": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "415": {$ref: "#/components/responses/Problem"}
        "422":
          description: The finished file is not a scan or contradicts `format`; an Idempotency-Key reused with another file.
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "423": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
        "460":
          description: The chunk does not match Upload-Checksum; it was discarded.
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
        "507": {$ref: "#/components/responses/Problem"}
    delete:
      summary: Remove a resumable upload and its bytes (tus termination)
      operationId: deleteUpload
      description: A finished upload's scan stays.
      parameters: [{$ref: "#/components/parameters/TusResumable"}]
      responses:
        "204":
          description: Removed.
          headers:
            Tus-Resumable: {$ref: "#/components/headers/TusResumable"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "412": {$ref: "#/components/responses/TusVersion"}
        "414": {$ref: "#/components/responses/Problem"}
        "423": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/scans/{id}:
    get:
      summary: A scan's metadata, its latest job and links
      operationId: getScan
      parameters: [{$ref: "#/components/parameters/Id"}]
      responses:
        "200":
          description: The scan.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Scan"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
    delete:
      summary: Delete a scan with its jobs, analysis, face samples, station files, checks and files
      operationId: deleteScan
      description: |
        Every check that uses the scan goes too. Refused while one of the scan's jobs is
        running: cancel it first (DELETE /api/v1/jobs/{id}) and wait until it is cancelled.
      parameters: [{$ref: "#/components/parameters/Id"}]
      responses:
        "200":
          description: Deleted; what went with it.
          content:
            application/json:
              schema:
                type: object
                required: [deleted_scan, jobs, assembly_checks, files]
                properties:
                  deleted_scan: {type: integer}
                  jobs: {type: integer}
                  assembly_checks: {type: integer}
                  files: {type: integer, description: "files removed from the data dir"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "409":
          description: One of its jobs is running (the detail names it).
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/scans/{id}/analysis:
    get:
      summary: Both end faces of the scan (plane, contour summary, corners, warnings, timings)
      operationId: getScanAnalysis
      description: The document of `towerscan analyze --json`, plus `scan_id` and `read`.
      parameters: [{$ref: "#/components/parameters/Id"}, {$ref: "#/components/parameters/IfNoneMatch"}]
      responses:
        "200":
          description: The analysis.
          headers:
            ETag: {$ref: "#/components/headers/ETag"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Analysis"}
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "409":
          description: Not analysed yet (the detail names the job and its state).
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/scans/{id}/faces/{face}/contour:
    get:
      summary: One end face's contour points (plan frame, mm)
      operationId: getFaceContour
      parameters:
        - {$ref: "#/components/parameters/Id"}
        - name: face
          in: path
          required: true
          schema: {type: string, enum: [upper, lower]}
      responses:
        "200":
          description: The rings (outer and inner boundaries) of the face.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Contour"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/scans/{id}/faces/{face}/plot.svg:
    get:
      summary: A picture of one end face (SVG)
      operationId: getFacePlot
      description: >-
        The face in its own plan frame (x along the longer side, y across, seen from above):
        an even sample of its points (at most 20,000, stored at analysis time), the outer and
        inner contours, the four corners labelled with their plan coordinates, a title block
        (tower, segment, scan, date, point counts, methods) and a scale bar in metres. A scan
        analysed before the samples were kept is drawn without points and says so.
      parameters:
        - {$ref: "#/components/parameters/IfNoneMatch"}
        - {$ref: "#/components/parameters/Id"}
        - name: face
          in: path
          required: true
          schema: {type: string, enum: [upper, lower]}
      responses:
        "200":
          description: The picture.
          headers:
            ETag: {$ref: "#/components/headers/ETag"}
          content:
            image/svg+xml:
              schema: {type: string}
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404":
          description: No such scan, or the scan has no such end face.
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "409":
          description: Not analysed yet (the detail names the job and its state).
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/webhook-deliveries:
    get:
      summary: Webhook deliveries, oldest first, one page at a time
      operationId: listWebhookDeliveries
      description: >-
        The outbox: every event queued for a callback URL, with its delivery's state, attempts
        and last error. A delivery that failed for good (max attempts or max age reached, or its
        URL no longer on the allow-list) stays here as failed.
      parameters:
        - name: state
          in: query
          schema: {$ref: "#/components/schemas/WebhookDeliveryState"}
        - {$ref: "#/components/parameters/Limit"}
        - {$ref: "#/components/parameters/Cursor"}
      responses:
        "200":
          description: One page.
          content:
            application/json:
              schema:
                type: object
                required: [webhook_deliveries, limit, links]
                properties:
                  webhook_deliveries: {type: array, items: {$ref: "#/components/schemas/WebhookDelivery"}}
                  limit: {type: integer}
                  links: {$ref: "#/components/schemas/PageLinks"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/jobs:
    get:
      summary: Jobs, oldest first, one page at a time
      operationId: listJobs
      parameters:
        - name: state
          in: query
          schema: {$ref: "#/components/schemas/JobState"}
        - name: scan_id
          in: query
          description: Only the jobs of this scan.
          schema: {type: integer, minimum: 1}
        - {$ref: "#/components/parameters/Limit"}
        - {$ref: "#/components/parameters/Cursor"}
      responses:
        "200":
          description: One page.
          content:
            application/json:
              schema:
                type: object
                required: [jobs, total, limit, links]
                properties:
                  jobs: {type: array, items: {$ref: "#/components/schemas/Job"}}
                  total: {type: integer, description: "jobs that match the filters, on all pages"}
                  limit: {type: integer}
                  links: {$ref: "#/components/schemas/PageLinks"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/jobs/{id}:
    get:
      summary: A job's state, stage and progress
      operationId: getJob
      parameters: [{$ref: "#/components/parameters/Id"}]
      responses:
        "200":
          description: The job.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
    delete:
      summary: Cancel a job
      operationId: cancelJob
      description: A queued job is cancelled at once (200); a running one stops at its next stage boundary (202).
      parameters: [{$ref: "#/components/parameters/Id"}]
      responses:
        "200":
          description: Cancelled.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "202":
          description: Cancellation requested; the job stops at its next stage boundary.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/jobs/{id}/retry:
    post:
      summary: Queue a failed or cancelled job again
      operationId: retryJob
      parameters: [{$ref: "#/components/parameters/Id"}]
      responses:
        "202":
          description: Queued.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/towers:
    get:
      summary: Towers, by name, one page at a time
      operationId: listTowers
      parameters:
        - {$ref: "#/components/parameters/Limit"}
        - {$ref: "#/components/parameters/Cursor"}
      responses:
        "200":
          description: One page of towers.
          content:
            application/json:
              schema:
                type: object
                required: [towers, limit, links]
                properties:
                  limit: {type: integer}
                  links: {$ref: "#/components/schemas/PageLinks"}
                  towers:
                    type: array
                    items:
                      type: object
                      properties:
                        name: {type: string}
                        segments: {type: integer}
                        created_at: {type: string, format: date-time}
                        links: {type: object}
                        tolerance_mm: {type: number, description: "The tolerance of the tower's checks, mm."}
                        tolerance_source: {type: string, enum: [tower, server], description: "Set for the tower (PUT), or the server's check_tolerance_mm."}
                        erection: {$ref: "#/components/schemas/TowerErectionTolerances"}
                        callback_url: {type: [string, "null"], description: "Where the tower's webhook events go; null: none."}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/towers/{tower}:
    put:
      summary: Set a tower's tolerances (its assembly checks' and its erection's)
      operationId: putTower
      description: >-
        tolerance_mm: the tolerance the tower's automatic checks (and manual ones without
        tolerance_mm) are created with from now on; null goes back to the server's
        check_tolerance_mm (10 mm by default). Checks already made keep theirs. The erection
        fields are what GET /api/v1/towers/{tower}/erection holds the tower to; null goes back
        to the server's erection_* setting. A field left out keeps the tower's value; at least
        one is needed. A tower not yet uploaded to is created.
      parameters: [{$ref: "#/components/parameters/TowerPath"}]
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              minProperties: 1
              additionalProperties: false
              properties:
                tolerance_mm:
                  oneOf: [{type: number, exclusiveMinimum: 0, exclusiveMaximum: 1000000}, {type: "null"}]
                verticality_ratio:
                  description: "verticality H/n: n (the server's default 4000)"
                  oneOf: [{type: number, exclusiveMinimum: 0, maximum: 10000000}, {type: "null"}]
                verticality_mm:
                  description: "a fixed verticality bound instead of H/n, mm; it wins over verticality_ratio"
                  oneOf: [{type: number, minimum: 0, maximum: 1000000}, {type: "null"}]
                corner_step_mm:
                  description: "largest in-plane step between mating corners, mm (default 3)"
                  oneOf: [{type: number, minimum: 0, maximum: 1000000}, {type: "null"}]
                min_contact_ratio:
                  description: "smallest share of a joint's gap cells in contact (default 0.5)"
                  oneOf: [{type: number, minimum: 0, maximum: 1}, {type: "null"}]
                max_shim_mm:
                  description: "thickest shim a correction may give, mm; beyond it the face is re-machined (default 6)"
                  oneOf: [{type: number, minimum: 0, maximum: 1000}, {type: "null"}]
                callback_url:
                  description: >-
                    Where the tower's webhook events are POSTed (docs/API.md, "Webhooks"); null: none.
                    It must be on the server's webhook_allow list, else 422.
                  oneOf: [{type: string, format: uri, maxLength: 2000}, {type: "null"}]
      responses:
        "200":
          description: The tower.
          content:
            application/json:
              schema:
                type: object
                properties:
                  name: {type: string}
                  segments: {type: integer}
                  created_at: {type: string, format: date-time}
                  tolerance_mm: {type: number}
                  tolerance_source: {type: string, enum: [tower, server]}
                  erection: {$ref: "#/components/schemas/TowerErectionTolerances"}
                  callback_url: {type: [string, "null"], description: "Where the tower's webhook events go; null: none."}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "415": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/towers/{tower}/segments:
    get:
      summary: A tower's segments by order, each with its scans and their states, one page at a time
      operationId: listTowerSegments
      parameters:
        - {$ref: "#/components/parameters/TowerPath"}
        - {$ref: "#/components/parameters/Limit"}
        - {$ref: "#/components/parameters/Cursor"}
      responses:
        "200":
          description: One page of segments, by order (those without an order last, by name).
          content:
            application/json:
              schema:
                type: object
                required: [tower, segments, limit, links]
                properties:
                  tower: {type: string}
                  limit: {type: integer}
                  links: {$ref: "#/components/schemas/PageLinks"}
                  segments:
                    type: array
                    items:
                      type: object
                      properties:
                        name: {type: string}
                        order: {type: [integer, "null"]}
                        created_at: {type: string}
                        scans: {type: array, items: {$ref: "#/components/schemas/Scan"}}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/towers/{tower}/assembly-checks:
    get:
      summary: A tower's assembly checks, oldest first, one page at a time
      operationId: listTowerChecks
      parameters:
        - {$ref: "#/components/parameters/TowerPath"}
        - {$ref: "#/components/parameters/Limit"}
        - {$ref: "#/components/parameters/Cursor"}
      responses:
        "200":
          description: One page of summaries (state, max error, pass/fail).
          content:
            application/json:
              schema:
                type: object
                required: [tower, assembly_checks, limit, links]
                properties:
                  tower: {type: string}
                  limit: {type: integer}
                  links: {$ref: "#/components/schemas/PageLinks"}
                  assembly_checks:
                    type: array
                    items: {$ref: "#/components/schemas/CheckSummary"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/towers/{tower}/erection:
    get:
      summary: The tower's virtual erection from the stored analyses of its segments
      operationId: getTowerErection
      description: >-
        Each segment's current (newest) scan, in order, seated on the one below; only the
        seating runs, so the answer follows every new or re-scanned segment. A segment with no
        analysed scan, or a gap in the orders, breaks the chain there: the joints above carry
        null tower figures, the top is null and the tower fails. Fields in docs/API.md,
        "Erection".
      parameters: [{$ref: "#/components/parameters/TowerPath"}]
      responses:
        "200":
          description: The erection document (the same as `towerscan erect --json`).
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Erection"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/towers/{tower}/erection.svg:
    get:
      summary: The erection elevation, axis offset against height in two views
      operationId: getTowerErectionSvg
      description: >-
        The tower frame's x and y views side by side: the axis offset (exaggerated) against
        height, the verticality funnel, each joint marked green (pass), red (fail) or grey
        (unknown); nothing above a break in the chain.
      parameters: [{$ref: "#/components/parameters/TowerPath"}]
      responses:
        "200":
          description: The picture.
          content:
            image/svg+xml:
              schema: {type: string}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/assembly-checks:
    get:
      summary: Assembly checks, oldest first, one page at a time
      operationId: listChecks
      parameters:
        - name: tower
          in: query
          schema: {type: string}
        - name: segment
          in: query
          description: Checks with a scan of this segment (either side).
          schema: {type: string}
        - name: scan_id
          in: query
          description: Checks that use this scan (either side); a scan's `links.assembly_checks`.
          schema: {type: integer, minimum: 1}
        - name: state
          in: query
          schema: {type: string, enum: [pending, succeeded, failed]}
        - name: current
          in: query
          schema: {type: boolean}
        - name: within_tolerance
          in: query
          description: The report's verdict; a check without a report (pending, failed) matches neither value.
          schema: {type: boolean}
        - {$ref: "#/components/parameters/Limit"}
        - {$ref: "#/components/parameters/Cursor"}
      responses:
        "200":
          description: One page of summaries.
          content:
            application/json:
              schema:
                type: object
                required: [assembly_checks, limit, links]
                properties:
                  assembly_checks: {type: array, items: {$ref: "#/components/schemas/CheckSummary"}}
                  limit: {type: integer}
                  links: {$ref: "#/components/schemas/PageLinks"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
    post:
      summary: Check segment N (upper_scan, its upper face) against N+1 (lower_scan, its lower face)
      operationId: createCheck
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              required: [upper_scan, lower_scan]
              additionalProperties: false
              properties:
                upper_scan: {type: integer, description: "scan of segment N"}
                lower_scan: {type: integer, description: "scan of segment N+1"}
                tolerance_mm: {type: number, exclusiveMinimum: 0, description: "mm; without it, the tower's (PUT /api/v1/towers/{tower}), else the server's check_tolerance_mm (10)"}
                mode:
                  type: string
                  enum: [seated, site]
                  default: seated
                  description: "seated: N+1's lower face set on N's upper face (scans in any frames); site: compared as the files lie (one common frame)."
                rule:
                  type: string
                  enum: [least_squares_corners, centroid_long_sides, minimax_corners]
                  default: least_squares_corners
                  description: The crew's in-plane rule when seated.
                contact_gap_mm: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 100, default: 0.5, description: "A gap-map cell is in contact at most this gap."}
      responses:
        "201":
          description: Both analyses were done; the report, computed at once.
          headers:
            Location: {schema: {type: string}}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/AssemblyCheck"}
        "202":
          description: Waiting for an analysis; poll the check.
          headers:
            Location: {schema: {type: string}}
          content:
            application/json:
              schema:
                type: object
                properties:
                  id: {type: integer}
                  state: {const: pending}
                  links: {type: object}
        "400":
          description: Not a JSON object of the fields below, a key given twice, or a key it does not take (the detail names it).
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "411": {$ref: "#/components/responses/Problem"}
        "413": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "415":
          description: The body is not sent as Content-Type application/json.
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "422":
          description: A scan does not exist; the scans are of two towers or of one segment; a scan's job failed or was cancelled; or the faces cannot be the same section (the check is stored as failed; `instance` links it).
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/assembly-checks/{id}:
    get:
      summary: The assembly report (the JSON of `towerscan check --json`) or, while pending, its state
      operationId: getCheck
      parameters: [{$ref: "#/components/parameters/Id"}, {$ref: "#/components/parameters/IfNoneMatch"}]
      responses:
        "200":
          description: The check.
          headers:
            ETag: {$ref: "#/components/headers/ETag"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/AssemblyCheck"}
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/assembly-checks/{id}/plot.svg:
    get:
      summary: A picture of the check in plan (SVG)
      operationId: getCheckPlot
      description: >-
        Drawn in the plan frame of segment N's upper face (x along the longer side, y across,
        seen from above), N+1 projected onto it: both outlines (N solid, N+1 dashed, with a
        legend), the four corners of each, labelled, the error vectors exaggerated by a factor
        the picture states ("error vectors × 50": the largest of 1, 2, 5 × 10^n that draws the
        largest error at most 5 % of the section), each corner's error in mm (red, bold and
        marked ✗ beyond the tolerance), a title block (tower, segments, date, tolerance,
        pass/fail) and a scale bar in metres. Names are XML-escaped.
      parameters: [{$ref: "#/components/parameters/Id"}, {$ref: "#/components/parameters/IfNoneMatch"}]
      responses:
        "200":
          description: The picture.
          headers:
            ETag: {$ref: "#/components/headers/ETag"}
          content:
            image/svg+xml:
              schema: {type: string}
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "409":
          description: >-
            The check is pending or failed, so there is no picture; the detail says which
            (and what it waits for, or why it failed) and `instance` links the check, whose
            JSON route answers 200 with its state document.
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/assembly-checks/{id}/report.pdf:
    get:
      summary: The signed report of the check (PDF)
      operationId: getCheckReport
      description: >-
        A4 pages drawn by cairo from the check's document and its picture (librsvg): a title
        block (project, tower, segments, scan files with SHA-256, software version, method,
        date, tolerance), the verdict, the corner table with pass/fail, placement and joint,
        the check picture and the gap map, the warnings, every method parameter, and fields
        for the inspector's name, signature, date and place (docs/REPORT.md, "The signed
        report"). Its text can be searched and copied.
      parameters:
        - {$ref: "#/components/parameters/Id"}
        - name: project
          in: query
          description: The project the title block names (a name as for towers); "(not given)" without it.
          schema: {type: string, maxLength: 200}
      responses:
        "200":
          description: The report (Content-Disposition inline, assembly-check-{id}.pdf).
          content:
            application/pdf:
              schema: {type: string, format: binary}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409":
          description: >-
            The check is pending or failed, so there is no report; as for plot.svg, the
            detail says which and `instance` links the check.
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

  /api/v1/towers/{tower}/erection/report.pdf:
    get:
      summary: The signed report of the tower's erection (PDF)
      operationId: getTowerErectionReport
      description: >-
        The erection of GET /api/v1/towers/{tower}/erection as A4 pages: a title block
        (project, tower, software version, method, date, tolerances and shim limits), the
        scan files of every segment with SHA-256, the verdict and the top, the joints with
        pass/fail and each break in the chain, the corrections with the predicted result after
        them, the elevation, the warnings and fields for the inspector (docs/REPORT.md, "The
        signed report").
      parameters:
        - {$ref: "#/components/parameters/TowerPath"}
        - name: project
          in: query
          description: The project the title block names (a name as for towers); "(not given)" without it.
          schema: {type: string, maxLength: 200}
      responses:
        "200":
          description: The report (Content-Disposition inline, erection-{tower}.pdf).
          content:
            application/pdf:
              schema: {type: string, format: binary}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}

webhooks:
  towerscanEvent:
    post:
      summary: An event POSTed to a tower's or scan's callback_url
      operationId: receiveTowerscanEvent
      description: >-
        Answer 2xx to acknowledge; anything else (or no answer within webhook_timeout_s) is
        retried with exponential backoff and jitter under the same id. Redirects are not followed.
      parameters:
        - {name: X-Towerscan-Delivery, in: header, required: true, schema: {type: string}}
        - {name: X-Towerscan-Event, in: header, required: true, schema: {$ref: "#/components/schemas/WebhookEventType"}}
        - {name: X-Towerscan-Timestamp, in: header, required: true, schema: {type: string, pattern: "^[0-9]+$"}}
        - {name: X-Towerscan-Signature, in: header, required: true, schema: {type: string, pattern: "^sha256=[0-9a-f]{64}$"}}
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/WebhookEvent"}
      responses:
        "200":
          description: Received (any 2xx).
        "400":
          description: Refused (a bad signature, say); retried like any other failure.

components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer

  parameters:
    Id:
      name: id
      in: path
      required: true
      schema: {type: integer, minimum: 1}
    Tower:
      name: tower
      in: query
      required: true
      description: Tower name (1–200 bytes of UTF-8, no control characters); stored as a name, never used as a path.
      schema: {type: string}
    TowerPath:
      name: tower
      in: path
      required: true
      description: Tower name, percent-encoded (a name may hold "/").
      schema: {type: string}
    Segment:
      name: segment
      in: query
      required: true
      description: Segment name (same rules as tower).
      schema: {type: string}
    Units:
      name: units
      in: query
      required: true
      description: Units of the coordinates in the file; reports are always mm.
      schema: {type: string, enum: [mm, m]}
    Order:
      name: order
      in: query
      description: Position of the segment in the tower; adjacent orders are checked automatically.
      schema: {type: integer}
    Format:
      name: format
      in: query
      schema: {type: string, enum: [ply, pcd, xyz, pts, csv, txt, asc, ptx, las, laz, e57]}
    Register:
      name: register
      in: query
      description: Refine the stations of a multi-station scan by point-to-plane ICP before the analysis.
      schema: {type: string, enum: [none, icp], default: none}
    DesignX:
      name: design_x
      in: query
      description: >-
        The orientation hint: the segment's design x direction in this scan's frame, as
        `x,y,z` (three numbers, not all zero). A seated check uses it to pair the corners when
        the section's geometry cannot tell the candidate turns apart (docs/REPORT.md, "placement").
      schema: {type: string, pattern: "^[^,]+,[^,]+,[^,]+$", example: "0.84,-0.54,0"}
    CallbackUrl:
      name: callback_url
      in: query
      description: >-
        Where this scan's job events (job.succeeded, job.failed) are POSTed, instead of its
        tower's callback_url. It must be on the server's webhook_allow list; otherwise, or with
        webhooks off, the upload is refused with 422 (urn:towerscan:problem:callback-not-allowed)
        before the body is read. See docs/API.md, "Webhooks".
      schema: {type: string, format: uri, maxLength: 2000}
    UploadId:
      name: id
      in: path
      required: true
      description: The upload's id (32 hex digits), from the creation's Location.
      schema: {type: string, pattern: "^[0-9a-f]{32}$"}
    TusResumable:
      name: Tus-Resumable
      in: header
      required: true
      description: The tus version the client speaks; anything but 1.0.0 is a 412.
      schema: {type: string, enum: ["1.0.0"]}
    Limit:
      name: limit
      in: query
      description: Rows on a page.
      schema: {type: integer, minimum: 1, maximum: 500, default: 50}
    Cursor:
      name: cursor
      in: query
      description: Where the page starts; an opaque token, taken from `links.next`.
      schema: {type: string}
    IfNoneMatch:
      name: If-None-Match
      in: header
      description: The ETag of the copy the client has (or `*`); 304 when it is still current.
      schema: {type: string}
    IdempotencyKey:
      name: Idempotency-Key
      in: header
      description: A retried upload with the same key, file and parameters returns the first answer instead of a second scan; the same key with another file (SHA-256) or other parameters is refused with 422 (problem type `urn:towerscan:problem:idempotency-key-reused`, its detail naming what differs). tower, segment, units, register, design_x and callback_url must be as the first time (given alike or left out alike); order and format when given.
      schema: {type: string, maxLength: 200}

  headers:
    ETag:
      description: A strong validator of the body's bytes; send it back as If-None-Match.
      schema: {type: string}

    TusResumable:
      description: "The tus version of the answer: 1.0.0."
      schema: {type: string}
    UploadOffset:
      description: The bytes the upload holds (fsynced), where the next PATCH starts.
      schema: {type: integer}
    UploadExpires:
      description: When the upload and its bytes are removed (RFC 9110 date; upload_expiry_s after creation).
      schema: {type: string}
    UploadLink:
      description: 'Once the file is a scan: `</api/v1/scans/N>; rel="scan", </api/v1/jobs/M>; rel="job"`.'
      schema: {type: string}

  responses:
    Forbidden:
      description: Without a token, a Host other than a loopback address (127.x, [::1]) or localhost, or a write from another site's page (Origin, Sec-Fetch-Site).
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    NotModified:
      description: Not modified (If-None-Match named the current ETag); no body.
      headers:
        ETag: {$ref: "#/components/headers/ETag"}
    Problem:
      description: RFC 9457 problem details.
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}

    TusVersion:
      description: The request does not speak tus 1.0.0 (no or another Tus-Resumable); Tus-Version names the one spoken.
      headers:
        Tus-Version: {description: "1.0.0", schema: {type: string}}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    UploadRefused:
      description: The upload was received whole but refused as a scan; the detail says why.
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}

  schemas:
    WebhookDeliveryState:
      type: string
      enum: [pending, delivering, delivered, failed]
    WebhookDelivery:
      type: object
      required: [id, type, url, tower, state, attempts, next_attempt_at, last_status, last_error, created_at, finished_at]
      properties:
        id: {type: string, description: "The delivery id, the same on every attempt (X-Towerscan-Delivery)."}
        type: {$ref: "#/components/schemas/WebhookEventType"}
        url: {type: string}
        tower: {type: [string, "null"]}
        state: {$ref: "#/components/schemas/WebhookDeliveryState"}
        attempts: {type: integer, description: "Attempts started so far."}
        next_attempt_at: {type: [string, "null"], format: date-time, description: "When a pending delivery is tried next."}
        last_status: {type: [integer, "null"], description: "The receiver's HTTP status at the last attempt; null without an answer."}
        last_error: {type: [string, "null"]}
        created_at: {type: string, format: date-time}
        finished_at: {type: [string, "null"], format: date-time}
    WebhookEventType:
      type: string
      enum: [job.succeeded, job.failed, check.created, tower.verdict_changed]
    WebhookEvent:
      type: object
      description: >-
        The body of every webhook POST. Headers: X-Towerscan-Delivery (the id), X-Towerscan-Event
        (the type), X-Towerscan-Timestamp (Unix seconds of this attempt) and X-Towerscan-Signature,
        `sha256=` and the hex HMAC-SHA256 of `<timestamp>.<body>` keyed with the server's
        webhook_secret (docs/SECURITY.md, "Webhooks").
      required: [id, type, created_at, data]
      additionalProperties: false
      properties:
        id: {type: string, description: "Stable across retries: deduplicate on it."}
        type: {$ref: "#/components/schemas/WebhookEventType"}
        created_at: {type: string, format: date-time, description: "When the event happened."}
        data:
          oneOf:
            - {$ref: "#/components/schemas/WebhookJobData"}
            - {$ref: "#/components/schemas/WebhookCheckData"}
            - {$ref: "#/components/schemas/WebhookVerdictData"}
    WebhookJobData:
      type: object
      description: job.succeeded and job.failed.
      required: [job_id, scan_id, tower, segment, state, error, finished_at]
      properties:
        job_id: {type: integer}
        scan_id: {type: integer}
        tower: {type: string}
        segment: {type: string}
        state: {type: string, enum: [succeeded, failed]}
        error: {type: [string, "null"]}
        finished_at: {type: [string, "null"], format: date-time}
    WebhookCheckData:
      type: object
      description: check.created; GET the check for its report.
      required: [check_id, tower, upper_scan, upper_segment, lower_scan, lower_segment, automatic, state]
      properties:
        check_id: {type: integer}
        tower: {type: string}
        upper_scan: {type: integer}
        upper_segment: {type: string}
        lower_scan: {type: integer}
        lower_segment: {type: string}
        automatic: {type: boolean}
        state: {type: string, enum: [pending, succeeded, failed]}
    WebhookVerdictData:
      type: object
      description: tower.verdict_changed; GET the tower's erection for the details.
      required: [tower, verdict, previous, segments]
      properties:
        tower: {type: string}
        verdict: {type: string, enum: [pass, fail]}
        previous: {type: [string, "null"], enum: [pass, fail, null]}
        segments: {type: integer, description: "Segments with an order in the erection."}
    TowerErectionTolerances:
      type: object
      description: What the tower's erection is held to, and whether each is the tower's own or the server's.
      properties:
        verticality_ratio: {type: number}
        verticality_mm: {type: [number, "null"]}
        corner_step_mm: {type: number}
        min_contact_ratio: {type: number}
        max_shim_mm: {type: number}
        sources: {type: object, additionalProperties: {type: string, enum: [tower, server]}}
    Erection:
      type: object
      required: [tower, segments, joints, top, tolerances, pass, corrections]
      properties:
        tower: {type: string}
        segments:
          type: array
          items:
            type: object
            properties:
              name: {type: string}
              order: {type: integer}
              analysed: {type: boolean}
              placed: {type: boolean}
              problem: {type: [string, "null"]}
              scan: {type: [integer, "null"]}
              sha256: {type: [string, "null"]}
        joints:
          type: array
          items:
            type: object
            properties:
              lower_segment: {type: string}
              upper_segment: {type: string}
              seated: {type: boolean}
              broken: {type: [string, "null"]}
              height_mm: {type: [number, "null"]}
              axis_offset_mm: {type: [array, "null"], items: {type: number}}
              lean_mrad: {type: [number, "null"]}
              lean_xy_mrad: {type: [array, "null"], items: {type: number}}
              verticality_limit_mm: {type: [number, "null"]}
              vertical_pass: {type: [boolean, "null"]}
              joint_lean_mrad: {type: [number, "null"]}
              twist_deg: {type: [number, "null"]}
              corner_steps_mm: {type: [object, "null"]}
              max_corner_step_mm: {type: [number, "null"]}
              step_pass: {type: [boolean, "null"]}
              contact_ratio: {type: [number, "null"]}
              contact_pass: {type: [boolean, "null"]}
              pass: {type: [boolean, "null"]}
              warnings: {type: array, items: {type: string}}
        top:
          type: [object, "null"]
          description: The top of the tower; null above a break in the chain.
          properties:
            height_mm: {type: number}
            axis_offset_mm: {type: array, items: {type: number}, description: "x, y from the design vertical, tower frame, mm"}
            offset_mm: {type: number, description: "the length of axis_offset_mm"}
            lean_mrad: {type: number}
            lean_xy_mrad: {type: array, items: {type: number}}
            verticality_limit_mm: {type: number, description: "H/n or the fixed bound at this height"}
            vertical_pass: {type: boolean}
        tolerances: {type: object}
        pass: {type: boolean}
        corrections: {type: array, items: {type: object}}
        after_corrections: {type: object}
        warnings: {type: array, items: {type: string}}
    Problem:
      type: object
      required: [type, title, status, detail]
      properties:
        type:
          type: string
          format: uri
          pattern: "^urn:towerscan:problem:[a-z-]+$"
          description: "What went wrong, for scripts to branch on: one of the URIs docs/API.md, \"Errors\", lists."
        title: {type: string}
        status: {type: integer}
        detail: {type: string, description: "what is wrong, e.g. \"segment is required\""}
        instance: {type: string}
    JobState:
      type: string
      enum: [queued, running, succeeded, failed, cancelled]
    Links:
      type: object
      additionalProperties: {type: string}
    PageLinks:
      type: object
      required: [self, next]
      properties:
        self: {type: string}
        next: {type: [string, "null"], description: "The next page (the same filters), or null on the last."}
    Upload:
      type: object
      description: A resumable upload (tus).
      required: [id, offset, length, created_at, expires_at, state, metadata]
      properties:
        id: {type: string}
        offset: {type: integer, description: bytes held}
        length: {type: integer, description: the file's size}
        created_at: {type: string, format: date-time}
        expires_at: {type: string, format: date-time}
        state:
          type: string
          description: "`receiving` until the last byte, then `stored` (a scan)."
          enum: [receiving, stored]
        metadata:
          type: object
          description: Upload-Metadata, decoded.
          additionalProperties: {type: string}
        scan:
          description: The scan the file became, as PUT /api/v1/scans answers it (absent once the scan is deleted).
          $ref: "#/components/schemas/UploadAccepted"
    UploadAccepted:
      type: object
      required: [scan_id, job_id, links]
      properties:
        scan_id: {type: integer}
        job_id: {type: integer}
        format: {type: string}
        size_bytes: {type: integer}
        sha256: {type: string}
        links: {$ref: "#/components/schemas/Links"}
    Job:
      type: object
      required: [id, scan_id, state, stage, progress, error, attempts, cancel_requested, created_at, started_at, finished_at, updated_at, links]
      properties:
        id: {type: integer}
        scan_id: {type: integer}
        state: {$ref: "#/components/schemas/JobState"}
        stage:
          type: string
          description: >-
            The stage the job is in, or stopped in: `queued` until it begins one (also while a
            worker starts it), then `read`, `analyse`, `preprocess`, `faces`, `contours`,
            `corners` and `done`.
          enum: [queued, read, analyse, preprocess, faces, contours, corners, done]
        progress: {type: number, minimum: 0, maximum: 1}
        error: {type: [string, "null"], description: "why a job failed"}
        attempts: {type: integer}
        cancel_requested: {type: boolean}
        created_at: {type: string}
        started_at: {type: [string, "null"]}
        finished_at: {type: [string, "null"]}
        updated_at: {type: string}
        links: {$ref: "#/components/schemas/Links"}
    Scan:
      type: object
      required: [id, tower, segment, order, units, format, size_bytes, sha256, original_name, created_at, state, job, links]
      properties:
        id: {type: integer}
        tower: {type: string}
        segment: {type: string}
        order: {type: [integer, "null"]}
        units: {type: string, enum: [mm, m]}
        format: {type: string}
        size_bytes: {type: integer}
        sha256: {type: string}
        original_name: {type: [string, "null"]}
        created_at: {type: string}
        state:
          description: The state of the scan's latest job (`unknown` for a scan without one).
          type: string
          enum: [queued, running, succeeded, failed, cancelled, unknown]
        analysed: {type: boolean}
        job:
          description: The latest job, or null.
          oneOf: [{$ref: "#/components/schemas/Job"}, {type: "null"}]
        links: {$ref: "#/components/schemas/Links"}
    Analysis:
      type: object
      required: [scan_id, input_points, kept_points, removed_fraction, axis, upper, lower, method, timings_ms, warnings]
      properties:
        scan_id: {type: integer}
        input_points: {type: integer}
        kept_points: {type: integer}
        removed_fraction: {type: number}
        denoise_leaf_mm: {type: number, description: "The leaf of the denoising voxel grid this scan was given."}
        axis: {$ref: "#/components/schemas/Vector3"}
        upper: {$ref: "#/components/schemas/Face"}
        lower: {$ref: "#/components/schemas/Face"}
        method: {$ref: "#/components/schemas/Method"}
        timings_ms: {type: object, additionalProperties: {type: number}}
        stages: {type: array, items: {$ref: "#/components/schemas/Stage"}}
        warnings: {type: array, items: {type: string}}
        read:
          type: object
          description: How the file was read.
          properties:
            format: {type: string}
            header_points: {type: integer}
            dropped_nonfinite: {type: integer}
            stations: {type: integer}
            elapsed_ms: {type: number}
            warnings: {type: array, items: {type: string}}
        stations:
          description: Multi-station scans only; per station its file, points, transform (row-major, mm), scanner position and ICP figures (docs/API.md).
          type: array
          items: {$ref: "#/components/schemas/Station"}
    Station:
      type: object
      required: [index, file, file_index, station_in_file, points, transform, origin_mm, icp, warnings]
      properties:
        index: {type: integer, description: "1-based, in upload order"}
        file: {type: string, description: "the client's file name"}
        file_index: {type: integer, description: "0-based index of the file it came from"}
        station_in_file: {type: integer, description: "0-based index within a multi-station PTX or E57 file"}
        points: {type: integer}
        transform: {$ref: "#/components/schemas/Matrix4"}
        origin_mm:
          description: Where the station's scanner stood, scan frame, mm (PTX and E57 stations; null for other formats).
          type: [array, "null"]
          items: {type: number}
        icp:
          description: Null without register=icp.
          oneOf:
            - {type: "null"}
            - type: object
              properties:
                anchor: {type: boolean}
                applied: {type: boolean}
                converged: {type: boolean}
                iterations: {type: integer}
                samples: {type: integer}
                correspondences: {type: integer}
                fitness: {type: number}
                rmse_mm: {type: number}
                correction_mm: {type: number}
                correction_deg: {type: number}
                correction: {$ref: "#/components/schemas/Matrix4"}
        warnings: {type: array, items: {type: string}}
    Matrix4:
      description: A 4x4 matrix, row-major (mm).
      type: array
      items: {type: array, items: {type: number}, minItems: 4, maxItems: 4}
      minItems: 4
      maxItems: 4
    Method:
      type: object
      description: >-
        The parameters that produced the analysis, so that it can be reproduced: contour
        (multiscale, alpha or raster), corners (linefit or extremum), seed, and every analysis
        parameter under the name `towerscan analyze --param NAME=VALUE` sets it by, dotted
        names as nested objects (docs/REPORT.md, "method", lists them with their stages).
      properties:
        contour: {type: string, enum: [multiscale, alpha, raster]}
        corners: {type: string, enum: [linefit, extremum]}
        seed: {type: integer}
        min_points: {type: integer}
        denoise: {type: boolean}
        denoise_leaf_mm: {type: number}
        denoise_max_voxels: {type: integer}
        denoise_min_typical_share: {type: number}
        denoise_sample_points: {type: integer}
        denoising: {type: object, description: "DenoiseParams, with ground and supports objects"}
        faces: {type: object, description: "EndFaceParams, with planes and axis objects (axis.up_hint: [x, y, z])"}
        contour_sample: {type: object}
        alphas_mm: {type: array, items: {type: number}}
        multiscale: {type: object}
        alpha_mm: {type: number}
        raster: {type: object}
        line_fit: {type: object}
        extremum_gamma: {type: number}
        extremum_score_window_mm: {type: number}
        face_sample_points: {type: integer}
        height_grid_cell_mm: {type: number}
      additionalProperties: true
    Face:
      type: [object, "null"]
      required: [side, plane, frame, contour, length_mm, width_mm, corner_method, corners, warnings]
      properties:
        scan: {type: integer, description: "Checks only: the scan's id, as upper_scan and lower_scan."}
        side: {type: string, enum: [upper, lower]}
        plane:
          type: object
          description: The face plane (scan frame, mm); `normal` points up along the axis.
          properties:
            normal: {$ref: "#/components/schemas/Vector3"}
            point_mm: {$ref: "#/components/schemas/Vector3"}
            rms_mm: {type: number}
            inliers: {type: integer}
        frame: {$ref: "#/components/schemas/PlanFrame"}
        face_points: {type: integer, description: "Scan points assigned to the face."}
        contour:
          type: object
          properties:
            method: {type: string}
            boundary_points: {type: integer, description: "Boundary points found (outer and inner)."}
            outer_length_mm: {type: number}
            rings: {type: integer}
            ring_vertices_mm:
              description: "Analysis only: the rings, as the contour route gives them."
              type: array
              items: {$ref: "#/components/schemas/Ring"}
        length_mm: {type: number}
        width_mm: {type: number}
        corner_method: {type: string}
        corners: {$ref: "#/components/schemas/Corners"}
        corner_details:
          type: object
          description: Each corner in the face's plan frame, with its 1-sigma uncertainty.
          properties:
            bottom_left: {$ref: "#/components/schemas/CornerDetail"}
            bottom_right: {$ref: "#/components/schemas/CornerDetail"}
            top_right: {$ref: "#/components/schemas/CornerDetail"}
            top_left: {$ref: "#/components/schemas/CornerDetail"}
        warnings: {type: array, items: {type: string}}
        height_grid:
          description: "Analysis only: the face's height field, per occupied cell of `cell_mm` in the plan frame (docs/REPORT.md)."
          type: object
          properties:
            cell_mm: {type: number}
            columns: {type: array, items: {type: string}, description: "ix, iy, count, mean_mm, std_mm, x_mm, y_mm"}
            cells: {type: array, items: {type: array, items: {type: number}, minItems: 7, maxItems: 7}}
    Vector3:
      type: array
      items: {type: number}
      minItems: 3
      maxItems: 3
    PlanFrame:
      type: object
      description: The face's plan frame; origin in the scan frame (mm), axes unit vectors.
      properties:
        origin_mm: {$ref: "#/components/schemas/Vector3"}
        x_axis: {$ref: "#/components/schemas/Vector3"}
        y_axis: {$ref: "#/components/schemas/Vector3"}
        z_axis: {$ref: "#/components/schemas/Vector3"}
    CornerDetail:
      type: object
      properties:
        plan_mm: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
        uncertainty_mm: {type: number}
    Stage:
      type: object
      description: One analysis stage, in order (docs/REPORT.md, "Scan analysis").
      properties:
        stage: {type: string}
        elapsed_ms: {type: number}
        cpu_ms: {type: number}
        peak_rss_mib: {type: number}
        points_in: {type: integer}
        points_out: {type: integer}
        points_used: {type: integer}
    Corners:
      type: object
      description: Scan frame, mm.
      properties:
        bottom_left: {type: array, items: {type: number}}
        bottom_right: {type: array, items: {type: number}}
        top_right: {type: array, items: {type: number}}
        top_left: {type: array, items: {type: number}}
    Contour:
      type: object
      required: [scan_id, side, method, frame, boundary_points, vertices, outer_length_mm, rings]
      properties:
        scan_id: {type: integer}
        side: {type: string, enum: [upper, lower]}
        method: {type: string}
        frame: {$ref: "#/components/schemas/PlanFrame"}
        boundary_points: {type: integer}
        vertices: {type: integer, description: "The rings' vertices in all."}
        outer_length_mm: {type: number}
        rings: {type: array, items: {$ref: "#/components/schemas/Ring"}}
    Ring:
      type: object
      description: A closed ring of a face's contour, plan frame, mm (docs/REPORT.md).
      properties:
        outer: {type: boolean}
        area_mm2: {type: number}
        length_mm: {type: number}
        vertices_mm: {type: array, items: {type: array, items: {type: number}, minItems: 2, maxItems: 2}}
    Placement:
      type: object
      description: How N+1 was carried into N's frame (docs/REPORT.md, "placement").
      required: [mode, rule, transform_4x4, rotation_deg, translation_mm, lean_mrad, lean_mm_at_top, twist_deg, orientation]
      properties:
        mode: {type: string, enum: [seated, site]}
        rule: {type: [string, "null"], enum: [least_squares_corners, centroid_long_sides, minimax_corners, null]}
        transform_4x4:
          description: "Row-major; p_N = T · p_N+1, N+1's scan frame to N's scan frame, mm. Identity in site mode."
          type: array
          items: {type: array, items: {type: number}, minItems: 4, maxItems: 4}
          minItems: 4
          maxItems: 4
        rotation_deg: {type: number}
        translation_mm: {type: array, items: {type: number}}
        lean_mrad: {type: number}
        lean_mm_at_top: {type: number}
        lean_height_mm: {type: number}
        lean_height_measured: {type: boolean}
        twist_deg: {type: number}
        orientation:
          type: object
          required: [chosen_deg, margin, ambiguous]
          properties:
            chosen_deg: {type: number, enum: [0, 90, 180, 270]}
            margin: {type: [number, "null"]}
            ambiguous: {type: boolean}
            hint_used: {type: boolean}
            candidates:
              type: array
              items:
                type: object
                properties:
                  turn_deg: {type: number}
                  score: {type: number}
                  score_sigma: {type: number}
                  corner_rms_mm: {type: number}
    FaceQuality:
      type: object
      properties:
        cells: {type: integer}
        flatness_rms_mm: {type: number}
        flatness_peak_to_valley_mm: {type: number}
        median_cell_uncertainty_mm: {type: [number, "null"]}
        max_cell_uncertainty_mm: {type: [number, "null"]}
        perpendicularity_mrad: {type: number}
        perpendicularity_mm: {type: number}
    Joint:
      type: object
      description: The joint after placement (docs/REPORT.md, "joint").
      properties:
        upper: {$ref: "#/components/schemas/FaceQuality"}
        lower: {$ref: "#/components/schemas/FaceQuality"}
        wedge_mrad: {type: number}
        rest:
          type: object
          description: How N+1 came to rest on N (docs/REPORT.md, "joint.rest").
          properties:
            kind: {type: string, enum: [plane_on_plane, facet, none]}
            depth_sigmas: {type: [number, "null"], description: "the facet's support cells' largest depth below the plane-on-plane rest, in sigmas; null when infinite (a noiseless field that is not flat)"}
        field_model:
          type: object
          description: The smooth model of the combined height field the gaps and the rest come from (docs/REPORT.md, "joint.field_model").
          properties:
            degree: {type: integer, minimum: 0, description: "of the polynomial in plan, chosen by BIC; 0: no model, every cell as measured"}
            scatter_mm: {type: number, description: "the cells' scatter beyond their std/√n about the model, 1-sigma"}
            cells_fitted: {type: integer}
            cells_as_measured: {type: integer, description: "fitted cells lying off the model (a local bump): kept as measured"}
        contact_gap_mm: {type: number}
        contact_ratio: {type: [number, "null"]}
        cells_in_contact: {type: integer}
        cells_with_verdict: {type: integer}
        cells_without_verdict: {type: integer}
        min_gap_mm: {type: [number, "null"]}
        max_gap_mm: {type: [number, "null"]}
        gap_map:
          type: object
          properties:
            cell_mm: {type: number}
            columns: {type: array, items: {type: string}, description: "ix, iy, x_mm, y_mm, gap_mm, uncertainty_mm, contact"}
            cells: {type: array, items: {type: array, minItems: 7, maxItems: 7}, description: "contact is true, false, or null (no verdict)"}
    CheckKind:
      type: string
      enum: [automatic, manual]
      description: automatic (made when neighbouring segments were analysed) or manual (POST).
    CheckCurrent:
      type: boolean
      description: Each of the check's scans is still the newest of its segment; a re-scan supersedes it.
    CheckSegments:
      type: object
      description: Tower, segment name and order of each scan (a deleted one is left out).
      properties:
        upper: {$ref: "#/components/schemas/SegmentRef"}
        lower: {$ref: "#/components/schemas/SegmentRef"}
    SegmentRef:
      type: object
      properties:
        tower: {type: string}
        segment: {type: string}
        order: {type: [integer, "null"]}
    CheckSummary:
      type: object
      required: [id, state, upper_scan, lower_scan, tolerance_mm, automatic, kind, current, segments, created_at, links]
      properties:
        id: {type: integer}
        state: {type: string, enum: [pending, succeeded, failed]}
        upper_scan: {type: integer}
        lower_scan: {type: integer}
        tolerance_mm: {type: number}
        automatic: {type: boolean}
        kind: {$ref: "#/components/schemas/CheckKind"}
        current: {$ref: "#/components/schemas/CheckCurrent"}
        segments: {$ref: "#/components/schemas/CheckSegments"}
        max_error_mm: {type: number}
        within_tolerance: {type: boolean}
        error: {type: string}
        created_at: {type: string}
        links: {$ref: "#/components/schemas/Links"}
    AssemblyCheck:
      type: object
      description: |
        When succeeded: exactly the report of `towerscan check --json` (upper, lower, pairs,
        max_error_mm, min_error_mm, tolerance_mm, within_tolerance, best_fit, placement,
        joint, method, timings_ms, warnings), plus the fields below.
      required: [id, state, upper_scan, lower_scan, tolerance_mm, automatic, kind, current, created_at, finished_at, segments, links]
      properties:
        id: {type: integer}
        state: {type: string, enum: [pending, succeeded, failed]}
        upper_scan: {type: integer}
        lower_scan: {type: integer}
        automatic: {type: boolean}
        kind: {$ref: "#/components/schemas/CheckKind"}
        current: {$ref: "#/components/schemas/CheckCurrent"}
        segments: {$ref: "#/components/schemas/CheckSegments"}
        created_at: {type: string}
        finished_at: {type: [string, "null"]}
        error: {type: string}
        waiting_for_scans: {type: array, items: {type: integer}}
        upper:
          description: N's upper face; `scan` is the scan's id (the CLI puts the file path).
          $ref: "#/components/schemas/Face"
        lower:
          description: N+1's lower face; `scan` is the scan's id (the CLI puts the file path).
          $ref: "#/components/schemas/Face"
        pairs:
          type: array
          items:
            type: object
            properties:
              corner: {type: string, description: "N's corner name"}
              lower_corner: {type: string, description: "N+1's own name of the corner set on it"}
              error_mm: {type: number}
              dx_mm: {type: number}
              dy_mm: {type: number}
              dz_mm: {type: number}
              in_plane_mm: {type: number, description: "the step between the outer plates in N's face plane"}
              in_plane_x_mm: {type: number, description: "its part along N's plan x (the long side)"}
              in_plane_y_mm: {type: number, description: "its part along N's plan y"}
              gap_mm: {type: number, description: "along N's face normal, N+1's corner above N's"}
        placement: {$ref: "#/components/schemas/Placement"}
        joint: {$ref: "#/components/schemas/Joint"}
        max_error_mm: {type: number}
        min_error_mm: {type: number}
        tolerance_mm: {type: number}
        within_tolerance: {type: boolean}
        best_fit: {type: object}
        method:
          allOf: [{$ref: "#/components/schemas/Method"}]
          description: The analyses' method, plus upper_/lower_contour_method and upper_/lower_corner_method, what each face used.
        timings_ms:
          type: object
          description: "`assembly`, and each scan's analysis stages as `upper_scan.<stage>`, `lower_scan.<stage>`."
          additionalProperties: {type: number}
        warnings:
          type: array
          description: "The check's (`assembly: `), then the faces' (`upper: `, `lower: `), then the scans' (`upper_scan: `, `lower_scan: `)."
          items: {type: string}
        links: {$ref: "#/components/schemas/Links"}
