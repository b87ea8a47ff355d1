#!/usr/bin/env python3
"""A small client of the towerscan HTTP API (docs/API.md, openapi.yaml).

Only the standard library and requests (Debian's python3-requests). Upload a scan (plain,
idempotent on retry, or resumable by tus 1.0), wait for its job, create and fetch assembly
checks and the tower's erection, walk the cursor-paged listings and download the reports.
Every error answer becomes a TowerscanError whose ``type`` is one of the URNs docs/API.md
lists, so a script branches on ``err.type`` rather than on ``err.detail``.
"""

from __future__ import annotations

import argparse
import base64
import hashlib
import json
import os
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Optional, TypeVar
from urllib.parse import urljoin

import requests

__all__ = ["Client", "Download", "TowerscanError"]

TUS_VERSION = "1.0.0"
DEFAULT_CHUNK_BYTES = 4 * 1024 * 1024
TERMINAL_JOB_STATES = ("succeeded", "failed", "cancelled")
# Answers worth sending again unchanged: busy or briefly unavailable.
RETRYABLE_STATUSES = (429, 502, 503, 504)
TRANSPORT_ERRORS = (requests.ConnectionError, requests.Timeout)
Progress = Callable[[int, int], None]
T = TypeVar("T")


class TowerscanError(Exception):
    """An error answer (RFC 9457 problem+json) or a transport failure the client gave up on.

    ``type`` is the problem's URN (``urn:towerscan:problem:not-found`` …); an answer without
    a problem document (a proxy's page) keeps ``about:blank``.
    """

    def __init__(self, status: int, type: str, title: str, detail: str,
                 instance: Optional[str] = None,
                 retry_after: Optional[float] = None) -> None:
        super().__init__(f"{status} {title}: {detail} ({type})")
        self.status = status
        self.type = type
        self.title = title
        self.detail = detail
        self.instance = instance
        self.retry_after = retry_after

    @classmethod
    def from_response(cls, response: requests.Response) -> "TowerscanError":
        """The problem document of an error answer (whatever its body holds)."""
        try:
            doc = response.json()
        except ValueError:
            doc = {}
        if not isinstance(doc, dict):
            doc = {}
        return cls(response.status_code, str(doc.get("type", "about:blank")),
                   str(doc.get("title", response.reason or "")),
                   str(doc.get("detail", response.text[:200])), doc.get("instance"),
                   retry_after(response))


def retry_after(response: requests.Response) -> Optional[float]:
    """Retry-After in seconds when the answer has one in delay-seconds form."""
    value = response.headers.get("Retry-After", "")
    return float(value) if value.strip().isdigit() else None


@dataclass
class Download:
    """What a download did: the ETag to send next time, and whether the body was unchanged
    (304: the destination file was left as it was)."""

    etag: Optional[str]
    not_modified: bool


class Client:
    """One towerscan server, e.g. ``Client("http://127.0.0.1:8080", token=...)``."""

    def __init__(self, base_url: str, token: Optional[str] = None, timeout_s: float = 60.0,
                 session: Optional[requests.Session] = None) -> None:
        self.base_url = base_url.rstrip("/") + "/"
        self.timeout_s = timeout_s
        self.session = session or requests.Session()
        if token:
            self.session.headers["Authorization"] = f"Bearer {token}"

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Closes the session's connections."""
        self.session.close()

    # -- plumbing ---------------------------------------------------------------------------

    def url(self, path: str) -> str:
        """An absolute URL for a path the server gave (``/api/v1/…``) or a full URL."""
        return urljoin(self.base_url, path)

    def request(self, method: str, path: str, *, expect: tuple[int, ...] = (200,),
                **kwargs: Any) -> requests.Response:
        """Sends one request; raises TowerscanError unless the status is in ``expect``."""
        kwargs.setdefault("timeout", self.timeout_s)
        response = self.session.request(method, self.url(path), **kwargs)
        if response.status_code not in expect:
            raise TowerscanError.from_response(response)
        return response

    def get_json(self, path: str, params: Optional[Mapping[str, Any]] = None) -> Any:
        """GET a JSON document."""
        return self.request("GET", path, params=params).json()

    def pages(self, path: str, key: str,
              params: Optional[Mapping[str, Any]] = None) -> Iterator[dict]:
        """Every row of a cursor-paged listing, following ``links.next`` to the last page."""
        page = self.get_json(path, params)
        while True:
            yield from page[key]
            following = page["links"]["next"]
            if following is None:
                return
            page = self.get_json(following)

    # -- uploads ----------------------------------------------------------------------------

    def upload(self, path: str | os.PathLike[str], tower: str, segment: str, *, units: str,
               order: Optional[int] = None, format: Optional[str] = None,
               design_x: Optional[tuple[float, float, float]] = None,
               idempotency_key: Optional[str] = None, attempts: int = 4) -> dict:
        """PUT /api/v1/scans with the file streamed as the body; returns the 202 answer
        (``scan_id``, ``job_id``, ``links``).

        Every attempt carries the same Idempotency-Key, so a retry after a dropped
        connection (or a 503 "too many uploads", after its Retry-After) gets the first
        answer back instead of storing the scan twice.
        """
        params = upload_params(tower, segment, units, order)
        if format:
            params["format"] = format
        if design_x:
            params["design_x"] = ",".join(repr(float(v)) for v in design_x)
        headers = {"Idempotency-Key": idempotency_key or str(uuid.uuid4()),
                   "Content-Type": "application/octet-stream"}

        def send() -> requests.Response:
            with open(path, "rb") as body:
                return self.request("PUT", "/api/v1/scans", expect=(202,), params=params,
                                    headers=headers, data=body)

        return with_retries(send, attempts).json()

    def upload_resumable(self, path: str | os.PathLike[str], tower: str, segment: str, *,
                         units: str, order: Optional[int] = None,
                         chunk_bytes: int = DEFAULT_CHUNK_BYTES, attempts: int = 8,
                         state_file: Optional[Path] = None,
                         progress: Optional[Progress] = None) -> dict:
        """Uploads by tus 1.0 (core, creation, checksum) under /api/v1/uploads and returns
        the scan the finished upload became (as ``upload`` does).

        The upload URL is kept in ``state_file`` (default: ``SCAN.towerscan-upload.json``
        beside the scan) under the file's path, size and mtime, so a later call, in this
        process or another, resumes from the server's offset instead of from zero. Each
        PATCH carries ``chunk_bytes`` and its SHA-256; a dropped connection or a refused
        chunk is followed by a HEAD and the rest from the offset it gives, at most
        ``attempts`` times in a row. ``progress(offset, size)`` is called at the offset
        each transfer starts from and after every chunk.
        """
        scan = Path(path)
        stat = scan.stat()
        state = ResumeState(state_file or scan.with_name(scan.name + ".towerscan-upload.json"))
        fingerprint = f"{scan.resolve()}:{stat.st_size}:{stat.st_mtime_ns}"
        location = state.get(fingerprint)
        offset = self.tus_offset(location) if location else None
        if location is None or offset is None:
            metadata = upload_params(tower, segment, units, order)
            metadata["filename"] = scan.name
            key = str(uuid.uuid4())
            location = with_retries(lambda: self.tus_create(stat.st_size, metadata, key),
                                    attempts)
            state.put(fingerprint, location)
            offset = 0
        if progress:
            progress(offset, stat.st_size)
        failures = 0
        with open(scan, "rb") as body:
            while offset < stat.st_size:
                body.seek(offset)
                chunk = body.read(chunk_bytes)
                try:
                    offset = int(self.tus_patch(location, offset, chunk)
                                 .headers["Upload-Offset"])
                    failures = 0
                except TRANSPORT_ERRORS + (TowerscanError,) as error:
                    failures += 1
                    if failures >= attempts or not resumable_failure(error):
                        raise
                    time.sleep(backoff_s(failures, error))
                    offset = self.tus_offset(location)
                    if offset is None:
                        raise TowerscanError(404, "urn:towerscan:problem:not-found",
                                             "Not Found", f"the upload {location} is gone")
                    if progress:
                        progress(offset, stat.st_size)
                    continue
                if progress:
                    progress(offset, stat.st_size)
        result = self.finished_upload(location)
        state.drop(fingerprint)
        return result

    def tus_create(self, size: int, metadata: Mapping[str, str],
                   idempotency_key: Optional[str] = None) -> str:
        """POST /api/v1/uploads (creation): the new upload's absolute URL. Under an
        Idempotency-Key a retried creation answers the same upload."""
        encoded = ",".join(f"{key} {base64.b64encode(value.encode()).decode()}"
                           for key, value in metadata.items())
        headers = {"Tus-Resumable": TUS_VERSION, "Upload-Length": str(size),
                   "Upload-Metadata": encoded, "Content-Length": "0"}
        if idempotency_key:
            headers["Idempotency-Key"] = idempotency_key
        response = self.request("POST", "/api/v1/uploads", expect=(201,), headers=headers)
        return urljoin(response.url, response.headers["Location"])

    def tus_head(self, location: str) -> requests.Response:
        """HEAD of an upload (``Upload-Offset``, ``Upload-Length``)."""
        return self.request("HEAD", location, headers={"Tus-Resumable": TUS_VERSION})

    def tus_offset(self, location: str) -> Optional[int]:
        """The upload's offset on the server; None when it is gone (404, 410: expired)."""
        try:
            return int(with_retries(lambda: self.tus_head(location), 4)
                       .headers["Upload-Offset"])
        except TowerscanError as error:
            if error.status in (404, 410):
                return None
            raise

    def tus_patch(self, location: str, offset: int, chunk: bytes) -> requests.Response:
        """PATCH one chunk at ``offset`` with its SHA-256 (checksum extension)."""
        digest = base64.b64encode(hashlib.sha256(chunk).digest()).decode()
        return self.request("PATCH", location, expect=(204,), data=chunk, headers={
            "Tus-Resumable": TUS_VERSION, "Upload-Offset": str(offset),
            "Content-Type": "application/offset+octet-stream",
            "Upload-Checksum": f"sha256 {digest}"})

    def finished_upload(self, location: str) -> dict:
        """The scan a finished tus upload became, as ``upload`` answers it (``scan_id``,
        ``job_id``, ``links``): GET of the upload, towerscan's own, holds it as ``scan``
        (HEAD and the last PATCH link it as rel="scan"). The one place that knows how the
        server names the scan."""
        doc = self.get_json(location)
        if "scan" not in doc:
            raise TowerscanError(200, "about:blank", "No scan",
                                 f"the upload {location} is {doc.get('state')}, not a scan")
        return doc["scan"]

    # -- jobs, scans, checks, towers --------------------------------------------------------

    def job(self, job_id: int) -> dict:
        """GET /api/v1/jobs/{id}."""
        return self.get_json(f"/api/v1/jobs/{job_id}")

    def wait(self, job_id: int, timeout_s: float = 600.0, interval_s: float = 0.25,
             max_interval_s: float = 5.0) -> dict:
        """Polls the job until it is succeeded, failed or cancelled and returns it.

        The interval grows by half each poll up to ``max_interval_s``; a Retry-After (on a
        busy answer or the document's) and passing connection errors are waited out.
        TimeoutError after ``timeout_s``.
        """
        return self.poll(f"/api/v1/jobs/{job_id}",
                         lambda doc: doc["state"] in TERMINAL_JOB_STATES,
                         timeout_s, interval_s, max_interval_s)

    def poll(self, path: str, done: Callable[[dict], bool], timeout_s: float,
             interval_s: float = 0.25, max_interval_s: float = 5.0) -> dict:
        """GETs ``path`` until ``done(document)``, with backoff (see ``wait``)."""
        deadline = time.monotonic() + timeout_s
        while True:
            pause = interval_s
            try:
                response = self.request("GET", path)
                doc = response.json()
                if done(doc):
                    return doc
                pause = max(pause, retry_after(response) or 0.0)
            except TRANSPORT_ERRORS:
                pass
            except TowerscanError as error:
                if error.status not in RETRYABLE_STATUSES:
                    raise
                pause = max(pause, error.retry_after or 0.0)
            if time.monotonic() + pause > deadline:
                raise TimeoutError(f"{path} not done after {timeout_s:g} s")
            time.sleep(pause)
            interval_s = min(interval_s * 1.5, max_interval_s)

    def scan(self, scan_id: int) -> dict:
        """GET /api/v1/scans/{id}."""
        return self.get_json(f"/api/v1/scans/{scan_id}")

    def scans(self, **filters: Any) -> Iterator[dict]:
        """Every scan matching the filters (tower, segment, state, current, limit)."""
        return self.pages("/api/v1/scans", "scans", query(filters))

    def jobs(self, **filters: Any) -> Iterator[dict]:
        """Every job matching the filters (state, scan_id, limit)."""
        return self.pages("/api/v1/jobs", "jobs", query(filters))

    def checks(self, **filters: Any) -> Iterator[dict]:
        """Every assembly-check summary matching the filters (tower, segment, scan_id,
        state, current, within_tolerance, limit)."""
        return self.pages("/api/v1/assembly-checks", "assembly_checks", query(filters))

    def towers(self, **filters: Any) -> Iterator[dict]:
        """Every tower, by name (limit)."""
        return self.pages("/api/v1/towers", "towers", query(filters))

    def segments(self, tower: str, **filters: Any) -> Iterator[dict]:
        """The tower's segments by order, each with its scans (limit)."""
        return self.pages(tower_path(tower, "segments"), "segments", query(filters))

    def create_check(self, upper_scan: int, lower_scan: int, **options: Any) -> dict:
        """POST /api/v1/assembly-checks: segment N (its upper face) against N+1. Options:
        tolerance_mm, mode, rule, contact_gap_mm. The report (201) or the pending check
        (202); a failed check raises TowerscanError (check-failed)."""
        body = {"upper_scan": upper_scan, "lower_scan": lower_scan, **options}
        return self.request("POST", "/api/v1/assembly-checks", expect=(201, 202),
                            json=body).json()

    def check(self, check_id: int) -> dict:
        """GET /api/v1/assembly-checks/{id}: the report once computed."""
        return self.get_json(f"/api/v1/assembly-checks/{check_id}")

    def wait_check(self, check_id: int, timeout_s: float = 600.0) -> dict:
        """Polls the check until it is no longer pending (as ``wait``)."""
        return self.poll(f"/api/v1/assembly-checks/{check_id}",
                         lambda doc: doc["state"] != "pending", timeout_s)

    def erection(self, tower: str) -> dict:
        """GET /api/v1/towers/{tower}/erection: the tower stacked from its stored scans."""
        return self.get_json(tower_path(tower, "erection"))

    # -- downloads --------------------------------------------------------------------------

    def download(self, path: str, dest: str | os.PathLike[str], etag: Optional[str] = None,
                 params: Optional[Mapping[str, Any]] = None) -> Download:
        """Streams ``path`` to ``dest`` (written whole or not at all). With ``etag`` (from
        an earlier Download) an unchanged resource answers 304 and ``dest`` is kept."""
        headers = {"If-None-Match": etag} if etag else {}
        with self.request("GET", path, expect=(200, 304), params=params, headers=headers,
                          stream=True) as response:
            if response.status_code == 304:
                return Download(response.headers.get("ETag", etag), True)
            part = Path(f"{dest}.part")
            with open(part, "wb") as out:
                for block in response.iter_content(1 << 20):
                    out.write(block)
            part.replace(Path(dest))
            return Download(response.headers.get("ETag"), False)

    def download_check(self, check_id: int, dest: str | os.PathLike[str],
                       kind: str = "json", etag: Optional[str] = None,
                       project: Optional[str] = None) -> Download:
        """A check's report: ``json`` (ETag), ``svg`` (its plan picture, ETag) or ``pdf``
        (the signed report, titled with ``project``)."""
        base = f"/api/v1/assembly-checks/{check_id}"
        paths = {"json": base, "svg": f"{base}/plot.svg", "pdf": f"{base}/report.pdf"}
        return self.download(paths[kind], dest, etag, query({"project": project}))

    def download_erection(self, tower: str, dest: str | os.PathLike[str], kind: str = "pdf",
                          project: Optional[str] = None) -> Download:
        """The tower's erection: ``pdf`` (the signed report) or ``svg`` (the elevation)."""
        paths = {"pdf": tower_path(tower, "erection/report.pdf"),
                 "svg": tower_path(tower, "erection.svg")}
        return self.download(paths[kind], dest, params=query({"project": project}))

    def download_face(self, scan_id: int, face: str, dest: str | os.PathLike[str],
                      etag: Optional[str] = None) -> Download:
        """One end face's picture (``upper`` or ``lower``), with its ETag."""
        return self.download(f"/api/v1/scans/{scan_id}/faces/{face}/plot.svg", dest, etag)


class ResumeState:
    """The upload URLs of unfinished resumable uploads, in a small JSON file."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def read(self) -> dict[str, str]:
        """Everything stored (nothing when the file is missing or unreadable)."""
        try:
            doc = json.loads(self.path.read_text())
        except (OSError, ValueError):
            return {}
        return doc if isinstance(doc, dict) else {}

    def get(self, fingerprint: str) -> Optional[str]:
        """The upload URL stored for the file, if any."""
        return self.read().get(fingerprint)

    def put(self, fingerprint: str, location: str) -> None:
        """Stores the upload URL (written to a temporary file, then renamed over)."""
        self.write({**self.read(), fingerprint: location})

    def drop(self, fingerprint: str) -> None:
        """Forgets a finished upload; removes the file once it holds nothing."""
        doc = self.read()
        doc.pop(fingerprint, None)
        if doc:
            self.write(doc)
        else:
            self.path.unlink(missing_ok=True)

    def write(self, doc: dict[str, str]) -> None:
        part = self.path.with_name(self.path.name + ".part")
        part.write_text(json.dumps(doc, indent=1))
        part.replace(self.path)


def upload_params(tower: str, segment: str, units: str, order: Optional[int]) -> dict[str, str]:
    """The query of PUT /scans, also the Upload-Metadata of a tus upload."""
    params = {"tower": tower, "segment": segment, "units": units}
    if order is not None:
        params["order"] = str(order)
    return params


def query(values: Mapping[str, Any]) -> dict[str, str]:
    """Query parameters without the unset ones; booleans as the server spells them."""
    return {key: (str(value).lower() if isinstance(value, bool) else str(value))
            for key, value in values.items() if value is not None}


def tower_path(tower: str, rest: str) -> str:
    """/api/v1/towers/{tower}/rest, the name percent-encoded."""
    return f"/api/v1/towers/{requests.utils.quote(tower, safe='')}/{rest}"


def resumable_failure(error: Exception) -> bool:
    """A failed PATCH worth a HEAD and another try: the transport broke, the offset or
    checksum disagreed (409, 460), or the server was busy."""
    if isinstance(error, TowerscanError):
        return error.status in (409, 460) + RETRYABLE_STATUSES
    return True


def backoff_s(failures: int, error: Exception) -> float:
    """Exponential backoff from 0.5 s, capped at 30 s; a Retry-After wins when longer."""
    pause = min(0.5 * 2 ** (failures - 1), 30.0)
    if isinstance(error, TowerscanError) and error.retry_after:
        pause = max(pause, error.retry_after)
    return pause


def with_retries(send: Callable[[], T], attempts: int) -> T:
    """``send()`` again after a transport error or a busy answer, at most ``attempts``
    times in all, with backoff_s between."""
    for failures in range(1, attempts + 1):
        try:
            return send()
        except TRANSPORT_ERRORS + (TowerscanError,) as error:
            busy = isinstance(error, TowerscanError) and error.status in RETRYABLE_STATUSES
            if failures == attempts or not (busy or isinstance(error, TRANSPORT_ERRORS)):
                raise
            time.sleep(backoff_s(failures, error))
    raise ValueError("attempts must be at least 1")


def run(client: Client, args: argparse.Namespace) -> dict:
    """The document one CLI command prints."""
    if args.command == "upload":
        where = (args.scan, args.tower, args.segment)
        if args.resumable:
            doc = client.upload_resumable(*where, units=args.units, order=args.order)
        else:
            doc = client.upload(*where, units=args.units, order=args.order)
        if args.wait:
            doc = client.wait(doc["job_id"])
    elif args.command == "wait":
        doc = client.wait(args.job, timeout_s=args.timeout_s)
    elif args.command == "check":
        options = {} if args.tolerance_mm is None else {"tolerance_mm": args.tolerance_mm}
        doc = client.create_check(args.upper_scan, args.lower_scan, **options)
        doc = client.wait_check(doc["id"])
    elif args.command == "erection":
        doc = client.erection(args.tower)
    elif args.check is not None:
        doc = vars(client.download_check(args.check, args.dest, args.kind))
    else:
        doc = vars(client.download_erection(args.tower, args.dest, args.kind))
    return doc


def main(argv: Optional[list[str]] = None) -> int:
    """``python3 towerscan.py upload|wait|check|erection|report …``; prints JSON.
    Exit 0 on success, 1 on an error answer (its problem JSON on stderr), 3 when the job
    failed or the check or tower is out of tolerance."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", default=os.environ.get("TOWERSCAN_URL", "http://127.0.0.1:8080"))
    parser.add_argument("--token", default=os.environ.get("TOWERSCAN_TOKEN"),
                        help="bearer token (default: $TOWERSCAN_TOKEN)")
    commands = parser.add_subparsers(dest="command", required=True)
    upload = commands.add_parser("upload", help="upload a scan and print the answer")
    upload.add_argument("scan")
    upload.add_argument("--tower", required=True)
    upload.add_argument("--segment", required=True)
    upload.add_argument("--units", required=True, choices=["mm", "m"])
    upload.add_argument("--order", type=int)
    upload.add_argument("--resumable", action="store_true", help="by tus, resuming a broken one")
    upload.add_argument("--wait", action="store_true", help="then wait for the job")
    wait = commands.add_parser("wait", help="wait for a job")
    wait.add_argument("job", type=int)
    wait.add_argument("--timeout-s", type=float, default=600.0)
    check = commands.add_parser("check", help="check scan N (upper) against N+1 (lower)")
    check.add_argument("upper_scan", type=int)
    check.add_argument("lower_scan", type=int)
    check.add_argument("--tolerance-mm", type=float)
    erection = commands.add_parser("erection", help="the tower's erection")
    erection.add_argument("tower")
    report = commands.add_parser("report", help="download a check's or a tower's report")
    report.add_argument("dest")
    target = report.add_mutually_exclusive_group(required=True)
    target.add_argument("--check", type=int)
    target.add_argument("--tower")
    report.add_argument("--kind", choices=["json", "svg", "pdf"], default="pdf")
    args = parser.parse_args(argv)

    try:
        with Client(args.url, token=args.token) as client:
            doc = run(client, args)
    except TowerscanError as error:
        print(json.dumps({"status": error.status, "type": error.type, "title": error.title,
                          "detail": error.detail}), file=sys.stderr)
        return 1
    print(json.dumps(doc, indent=2))
    failed = doc.get("state") in ("failed", "cancelled") or doc.get("within_tolerance") is False
    return 3 if failed or doc.get("pass") is False else 0


if __name__ == "__main__":
    sys.exit(main())
