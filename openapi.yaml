openapi: 3.1.0
info:
  title: towerscan
  version: 0.1.0
  summary: Virtual pre-assembly of steel bridge-tower segments from laser scans.
  description: |
    Upload a scan of each segment, poll its job, and fetch the assembly check between
    adjacent segments: the corner-by-corner errors between segment N's upper end face
    and segment N+1's lower end face, in millimetres, in the scans' frame.

    Every error (4xx and 5xx) is `application/problem+json` (RFC 9457). Every response
    carries an `X-Request-Id` header, also written to the server's request log.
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
      security: []
      responses:
        "200":
          description: The process answers.
          content:
            application/json:
              schema: {type: object, properties: {status: {const: ok}}}
  /:
    get:
      summary: The dashboard (a static page; it asks for the token and sends it to the API)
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
  /app.js:
    get:
      summary: The dashboard's script
      security: []
      responses:
        "200":
          description: The file.
          content:
            text/javascript: {schema: {type: string}}
        "304": {description: Not modified.}
  /style.css:
    get:
      summary: The dashboard's style sheet
      security: []
      responses:
        "200":
          description: The file.
          content:
            text/css: {schema: {type: string}}
        "304": {description: Not modified.}
  /favicon.svg:
    get:
      summary: The dashboard's icon
      security: []
      responses:
        "200":
          description: The file.
          content:
            image/svg+xml: {schema: {type: string}}
        "304": {description: Not modified.}
  /readyz:
    get:
      summary: Readiness (database open, free disk above the threshold)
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
        "503": {$ref: "#/components/responses/Problem"}
  /metrics:
    get:
      summary: Prometheus metrics (text exposition format 0.0.4)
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
        "401": {$ref: "#/components/responses/Problem"}

  /api/v1/scans:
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
        "422":
          description: Not a scan, or a content that contradicts `format`; an Idempotency-Key reused with another file (SHA-256) or other parameters.
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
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

  /api/v1/scans/{id}:
    get:
      summary: A scan's metadata, its latest job and links
      parameters: [{$ref: "#/components/parameters/Id"}]
      responses:
        "200":
          description: The scan.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Scan"}
        "401": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
    delete:
      summary: Delete a scan with its jobs, analysis, face samples, station files, checks and files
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
        "401": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409":
          description: One of its jobs is running (the detail names it).
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}

  /api/v1/scans/{id}/analysis:
    get:
      summary: Both end faces of the scan (plane, contour summary, corners, warnings, timings)
      description: The document of `towerscan analyze --json`, plus `scan_id` and `read`.
      parameters: [{$ref: "#/components/parameters/Id"}]
      responses:
        "200":
          description: The analysis.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Analysis"}
        "401": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409":
          description: Not analysed yet (the detail names the job and its state).
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}

  /api/v1/scans/{id}/faces/{face}/contour:
    get:
      summary: One end face's contour points (plan frame, mm)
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
        "401": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}

  /api/v1/scans/{id}/faces/{face}/plot.svg:
    get:
      summary: A picture of one end face (SVG)
      description: >-
        The face in its own plan frame (x along the longer side, y across, seen from above):
        an even sample of its points (at most 20,000, stored at analysis time), the outer and
        inner contours, the four corners labelled with their plan coordinates, a title block
        (tower, segment, scan, date, point counts, methods) and a scale bar in metres. A scan
        analysed before the samples were kept is drawn without points and says so.
      parameters:
        - {$ref: "#/components/parameters/Id"}
        - name: face
          in: path
          required: true
          schema: {type: string, enum: [upper, lower]}
      responses:
        "200":
          description: The picture.
          content:
            image/svg+xml:
              schema: {type: string}
        "401": {$ref: "#/components/responses/Problem"}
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

  /api/v1/jobs:
    get:
      summary: Jobs, oldest first, paginated
      parameters:
        - name: state
          in: query
          schema: {$ref: "#/components/schemas/JobState"}
        - name: limit
          in: query
          schema: {type: integer, minimum: 1, maximum: 500, default: 50}
        - name: offset
          in: query
          schema: {type: integer, minimum: 0, default: 0}
      responses:
        "200":
          description: One page.
          content:
            application/json:
              schema:
                type: object
                required: [jobs, total, limit, offset, links]
                properties:
                  jobs: {type: array, items: {$ref: "#/components/schemas/Job"}}
                  total: {type: integer}
                  limit: {type: integer}
                  offset: {type: integer}
                  links:
                    type: object
                    properties:
                      self: {type: string}
                      next: {type: [string, "null"]}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}

  /api/v1/jobs/{id}:
    get:
      summary: A job's state, stage and progress
      parameters: [{$ref: "#/components/parameters/Id"}]
      responses:
        "200":
          description: The job.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "401": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
    delete:
      summary: Cancel a job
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
        "401": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}

  /api/v1/jobs/{id}/retry:
    post:
      summary: Queue a failed or cancelled job again
      parameters: [{$ref: "#/components/parameters/Id"}]
      responses:
        "202":
          description: Queued.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "401": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}

  /api/v1/towers:
    get:
      summary: Towers that have scans
      responses:
        "200":
          description: The towers.
          content:
            application/json:
              schema:
                type: object
                properties:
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
        "401": {$ref: "#/components/responses/Problem"}

  /api/v1/towers/{tower}:
    put:
      summary: Set the tolerance of a tower's assembly checks
      description: >-
        The tolerance the tower's automatic checks (and manual ones without tolerance_mm) are
        created with from now on; null goes back to the server's check_tolerance_mm (10 mm by
        default). A tower not yet uploaded to is created. Checks already made keep theirs.
      parameters: [{$ref: "#/components/parameters/TowerPath"}]
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              required: [tolerance_mm]
              additionalProperties: false
              properties:
                tolerance_mm:
                  oneOf: [{type: number, exclusiveMinimum: 0, exclusiveMaximum: 1000000}, {type: "null"}]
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
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "415": {$ref: "#/components/responses/Problem"}

  /api/v1/towers/{tower}/segments:
    get:
      summary: A tower's segments, each with its scans and their states
      parameters: [{$ref: "#/components/parameters/TowerPath"}]
      responses:
        "200":
          description: The segments, by order.
          content:
            application/json:
              schema:
                type: object
                properties:
                  tower: {type: string}
                  segments:
                    type: array
                    items:
                      type: object
                      properties:
                        name: {type: string}
                        order: {type: [integer, "null"]}
                        created_at: {type: string}
                        scans: {type: array, items: {$ref: "#/components/schemas/Scan"}}
        "401": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}

  /api/v1/towers/{tower}/assembly-checks:
    get:
      summary: A tower's assembly checks
      parameters: [{$ref: "#/components/parameters/TowerPath"}]
      responses:
        "200":
          description: Summaries (state, max error, pass/fail).
          content:
            application/json:
              schema:
                type: object
                properties:
                  tower: {type: string}
                  assembly_checks:
                    type: array
                    items: {$ref: "#/components/schemas/CheckSummary"}
        "401": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}

  /api/v1/assembly-checks:
    post:
      summary: Check segment N (upper_scan, its upper face) against N+1 (lower_scan, its lower face)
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
        "411": {$ref: "#/components/responses/Problem"}
        "413": {$ref: "#/components/responses/Problem"}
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

  /api/v1/assembly-checks/{id}:
    get:
      summary: The assembly report (the JSON of `towerscan check --json`) or, while pending, its state
      parameters: [{$ref: "#/components/parameters/Id"}]
      responses:
        "200":
          description: The check.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/AssemblyCheck"}
        "401": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}

  /api/v1/assembly-checks/{id}/plot.svg:
    get:
      summary: A picture of the check in plan (SVG)
      description: >-
        Drawn in the plan frame of segment N's upper face (x along the longer side, y across,
        seen from above), N+1 projected onto it: both outlines (N solid, N+1 dashed, with a
        legend), the four corners of each, labelled, the error vectors exaggerated by a factor
        the picture states ("error vectors × 50": the largest of 1, 2, 5 × 10^n that draws the
        largest error at most 5 % of the section), each corner's error in mm (red, bold and
        marked ✗ beyond the tolerance), a title block (tower, segments, date, tolerance,
        pass/fail) and a scale bar in metres. Names are XML-escaped.
      parameters: [{$ref: "#/components/parameters/Id"}]
      responses:
        "200":
          description: The picture.
          content:
            image/svg+xml:
              schema: {type: string}
        "401": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409":
          description: >-
            The check is pending or failed, so there is no picture; the detail says which
            (and what it waits for, or why it failed) and `instance` links the check, whose
            JSON route answers 200 with its state document.
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}

  /api/v1/assembly-checks/{id}/report.pdf:
    get:
      summary: The signed report of the check (PDF)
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
    IdempotencyKey:
      name: Idempotency-Key
      in: header
      description: A retried upload with the same key, file and parameters returns the first answer instead of a second scan; the same key with another file (SHA-256) or other parameters is refused with 422.
      schema: {type: string, maxLength: 200}

  responses:
    Problem:
      description: RFC 9457 problem details.
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}

  schemas:
    Problem:
      type: object
      required: [type, title, status, detail]
      properties:
        type: {type: string, default: "about:blank"}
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
      required: [id, scan_id, state, stage, progress]
      properties:
        id: {type: integer}
        scan_id: {type: integer}
        state: {$ref: "#/components/schemas/JobState"}
        stage: {type: string}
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
        state: {$ref: "#/components/schemas/JobState"}
        analysed: {type: boolean}
        job: {$ref: "#/components/schemas/Job"}
        links: {$ref: "#/components/schemas/Links"}
    Analysis:
      type: object
      properties:
        scan_id: {type: integer}
        input_points: {type: integer}
        kept_points: {type: integer}
        removed_fraction: {type: number}
        axis: {type: array, items: {type: number}}
        upper: {$ref: "#/components/schemas/Face"}
        lower: {$ref: "#/components/schemas/Face"}
        method: {$ref: "#/components/schemas/Method"}
        timings_ms: {type: object, additionalProperties: {type: number}}
        warnings: {type: array, items: {type: string}}
        read: {type: object}
        stations:
          description: Multi-station scans only; per station its file, points, transform (row-major, mm), scanner position and ICP figures (docs/API.md).
          type: array
          items:
            type: object
            properties:
              origin_mm:
                description: Where the station's scanner stood, scan frame, mm (PTX and E57 stations; null for other formats).
                type: [array, "null"]
                items: {type: number}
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
      properties:
        side: {type: string, enum: [upper, lower]}
        plane: {type: object}
        frame: {type: object}
        contour: {type: object}
        length_mm: {type: number}
        width_mm: {type: number}
        corner_method: {type: string}
        corners: {$ref: "#/components/schemas/Corners"}
        warnings: {type: array, items: {type: string}}
        height_grid:
          description: "Analysis only: the face's height field, per occupied cell of `cell_mm` in the plan frame (docs/REPORT.md)."
          type: object
          properties:
            cell_mm: {type: number}
            columns: {type: array, items: {type: string}, description: "ix, iy, count, mean_mm, std_mm, x_mm, y_mm"}
            cells: {type: array, items: {type: array, items: {type: number}, minItems: 7, maxItems: 7}}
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
      properties:
        scan_id: {type: integer}
        side: {type: string}
        method: {type: string}
        frame: {type: object}
        rings:
          type: array
          items:
            type: object
            properties:
              outer: {type: boolean}
              area_mm2: {type: number}
              length_mm: {type: number}
              vertices_mm: {type: array, items: {type: array, items: {type: number}}}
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
      required: [id, state, upper_scan, lower_scan, created_at]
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
          description: N's upper face; `scan` is the scan id as a string (the CLI puts the file path).
          allOf:
            - {$ref: "#/components/schemas/Face"}
            - {type: object, properties: {scan: {type: string}}}
        lower:
          description: N+1's lower face; `scan` is the scan id as a string (the CLI puts the file path).
          allOf:
            - {$ref: "#/components/schemas/Face"}
            - {type: object, properties: {scan: {type: string}}}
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
