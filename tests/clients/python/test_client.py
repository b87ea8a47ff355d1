"""clients/python/towerscan.py against the real `towerscan serve` (harness.Server): uploads
with an idempotent retry, waits, checks, the erection, paged listings, downloads with ETag,
the error's type, and the resumable (tus) upload resumed after a broken connection."""

from __future__ import annotations

import hashlib
import socket
import sys
import tempfile
import threading
import time
import unittest
from pathlib import Path

import requests

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "clients" / "python"))

import towerscan  # noqa: E402
from harness import CuttingProxy, Server, synth_pair  # noqa: E402

TOKEN = "python-client-token"


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


class ServerTest(unittest.TestCase):
    """One server (and one synthetic pair) for the test class; each test its own tower."""

    server_args: tuple[str, ...] = ("--workers", "1", "--threads-per-job", "2")
    folder: tempfile.TemporaryDirectory[str]
    root: Path
    upper: Path
    lower: Path
    server: Server
    client: towerscan.Client

    @classmethod
    def setUpClass(cls) -> None:
        cls.folder = tempfile.TemporaryDirectory(prefix="towerscan-pyclient-")
        cls.root = Path(cls.folder.name)
        cls.upper, cls.lower = synth_pair(cls.root / "pair")
        cls.server = Server(cls.root, TOKEN, *cls.server_args)
        cls.client = towerscan.Client(cls.server.url, token=TOKEN)

    @classmethod
    def tearDownClass(cls) -> None:
        cls.client.close()
        cls.server.stop()
        cls.folder.cleanup()

    def upload_pair(self, tower: str) -> tuple[dict, dict]:
        upper = self.client.upload(self.upper, tower, "S1", units="mm", order=1)
        lower = self.client.upload(self.lower, tower, "S2", units="mm", order=2)
        return upper, lower


class ClientTest(ServerTest):
    def test_a_retry_after_the_answer_was_lost_stores_no_second_scan(self) -> None:
        proxy = CuttingProxy(self.server.port, drop_answer=True)
        self.addCleanup(proxy.close)
        via_proxy = towerscan.Client(proxy.url, token=TOKEN)
        self.addCleanup(via_proxy.close)
        answer = via_proxy.upload(self.upper, "Idem", "S1", units="mm", order=1)
        self.assertEqual(proxy.broken, 1)
        self.assertEqual(proxy.connections, 2)
        scans = list(self.client.scans(tower="Idem"))
        self.assertEqual([s["id"] for s in scans], [answer["scan_id"]])
        self.assertEqual(answer["sha256"], sha256(self.upper))
        # Without the key's replay the same retry would have made a second scan.
        self.client.upload(self.upper, "Idem", "S1", units="mm", order=1)
        self.assertEqual(len(list(self.client.scans(tower="Idem"))), 2)

    def test_check_erection_and_reports_with_etags(self) -> None:
        upper, lower = self.upload_pair("Pair")
        for answer in (upper, lower):
            self.assertEqual(self.client.wait(answer["job_id"], timeout_s=300)["state"],
                             "succeeded")
        made = self.client.create_check(upper["scan_id"], lower["scan_id"], tolerance_mm=50)
        check = self.client.wait_check(made["id"], timeout_s=300)
        self.assertEqual(check["state"], "succeeded")
        self.assertEqual(check["upper_scan"], upper["scan_id"])
        self.assertTrue(check["within_tolerance"])

        folder = self.root / "reports"
        folder.mkdir()
        for kind, magic in (("json", b"{"), ("svg", b"<svg")):
            dest = folder / f"check.{kind}"
            first = self.client.download_check(made["id"], dest, kind)
            self.assertFalse(first.not_modified)
            self.assertIsNotNone(first.etag)
            self.assertIn(magic, dest.read_bytes()[:200])
            dest.write_bytes(b"kept")
            again = self.client.download_check(made["id"], dest, kind, etag=first.etag)
            self.assertTrue(again.not_modified)
            self.assertEqual(dest.read_bytes(), b"kept")
        pdf = folder / "check.pdf"
        self.client.download_check(made["id"], pdf, "pdf", project="Bridge X")
        self.assertEqual(pdf.read_bytes()[:5], b"%PDF-")
        face = folder / "upper.svg"
        etag = self.client.download_face(upper["scan_id"], "upper", face).etag
        self.assertTrue(self.client.download_face(upper["scan_id"], "upper", face,
                                                  etag=etag).not_modified)

        erection = self.client.erection("Pair")
        self.assertEqual([s["name"] for s in erection["segments"]], ["S1", "S2"])
        self.assertEqual(len(erection["joints"]), 1)
        self.client.download_erection("Pair", folder / "erection.pdf")
        self.assertEqual((folder / "erection.pdf").read_bytes()[:5], b"%PDF-")
        self.client.download_erection("Pair", folder / "erection.svg", "svg")
        self.assertIn(b"<svg", (folder / "erection.svg").read_bytes()[:200])

    def test_listings_follow_their_cursors(self) -> None:
        ids = [self.client.upload(self.upper, "List", f"S{i}", units="mm")["scan_id"]
               for i in range(5)]
        self.assertEqual([s["id"] for s in self.client.scans(tower="List", limit=2)], ids)
        jobs = list(self.client.jobs(scan_id=ids[3], limit=1))
        self.assertEqual([j["scan_id"] for j in jobs], [ids[3]])
        self.assertEqual([s["name"] for s in self.client.segments("List", limit=2)],
                         [f"S{i}" for i in range(5)])
        names = [t["name"] for t in self.client.towers(limit=1)]
        self.assertIn("List", names)
        self.assertEqual(names, sorted(set(names)))
        self.assertEqual(list(self.client.checks(tower="List", current=True)), [])

    def test_errors_carry_the_problem_type(self) -> None:
        stranger = towerscan.Client(self.server.url, token="wrong")
        self.addCleanup(stranger.close)
        cases = [
            (lambda: self.client.job(999999), 404, "urn:towerscan:problem:not-found"),
            (lambda: list(self.client.scans(colour="red")), 400,
             "urn:towerscan:problem:unknown-parameter"),
            (lambda: stranger.job(1), 401,
             "urn:towerscan:problem:unauthorized"),
            (lambda: self.client.create_check(999998, 999999), 422,
             "urn:towerscan:problem:unprocessable"),
        ]
        for call, status, type in cases:
            with self.subTest(type=type):
                with self.assertRaises(towerscan.TowerscanError) as caught:
                    call()
                self.assertEqual(caught.exception.status, status)
                self.assertEqual(caught.exception.type, type)
                self.assertTrue(caught.exception.title)
                self.assertTrue(caught.exception.detail)

    def test_wait_gives_up_at_its_timeout(self) -> None:
        answer = self.client.upload(self.lower, "Slow", "S1", units="mm")
        with self.assertRaises(TimeoutError):
            self.client.wait(answer["job_id"], timeout_s=0.0)
        self.assertEqual(self.client.wait(answer["job_id"], timeout_s=300)["state"],
                         "succeeded")


class BusyServerTest(ServerTest):
    server_args = ("--workers", "1", "--max-concurrent-uploads", "1")

    def test_an_upload_refused_as_busy_is_sent_again_after_retry_after(self) -> None:
        # Another upload holds the only slot for a second, then gives up.
        holder = socket.create_connection(("127.0.0.1", self.server.port))
        holder.sendall(b"PUT /api/v1/scans?tower=Busy&segment=X&units=mm HTTP/1.1\r\n"
                       b"Host: 127.0.0.1\r\nAuthorization: Bearer " + TOKEN.encode() +
                       b"\r\nContent-Length: 100000\r\n\r\nply\n")
        threading.Timer(1.0, holder.close).start()
        time.sleep(0.2)
        start = time.monotonic()
        answer = self.client.upload(self.upper, "Busy", "S1", units="mm")
        # The 503's Retry-After is 5 s; the client's own first backoff would be 0.5 s.
        self.assertGreaterEqual(time.monotonic() - start, 5.0)
        self.assertEqual(self.client.scan(answer["scan_id"])["tower"], "Busy")


class ResumableUploadTest(ServerTest):
    def test_an_interrupted_upload_resumes_from_the_servers_offset(self) -> None:
        size = self.upper.stat().st_size
        chunk = 256 * 1024
        self.assertGreater(size, 4 * chunk)
        state = self.root / "resume.json"
        proxy = CuttingProxy(self.server.port, cut_after=2 * chunk + chunk // 2)
        self.addCleanup(proxy.close)
        via_proxy = towerscan.Client(proxy.url, token=TOKEN)
        self.addCleanup(via_proxy.close)
        with self.assertRaises(requests.ConnectionError):
            via_proxy.upload_resumable(self.upper, "Tus", "S1", units="mm", order=1,
                                       chunk_bytes=chunk, attempts=1, state_file=state)
        self.assertEqual(proxy.broken, 1)
        self.assertTrue(state.exists())

        # A new client (as a new process would) resumes from the offset the server has.
        offsets: list[int] = []
        resumed = towerscan.Client(proxy.url, token=TOKEN)
        self.addCleanup(resumed.close)
        answer = resumed.upload_resumable(self.upper, "Tus", "S1", units="mm", order=1,
                                          chunk_bytes=chunk, state_file=state,
                                          progress=lambda done, total: offsets.append(done))
        self.assertGreaterEqual(offsets[0], 2 * chunk)
        self.assertLess(offsets[0], size)
        self.assertEqual(offsets[-1], size)
        self.assertFalse(state.exists())
        scan = self.client.scan(answer["scan_id"])
        self.assertEqual(scan["sha256"], sha256(self.upper))
        self.assertEqual((scan["tower"], scan["segment"], scan["order"]), ("Tus", "S1", 1))
        stored = self.server.data_dir / "scans" / f"{answer['scan_id']}.ply"
        self.assertEqual(sha256(stored), sha256(self.upper))
        self.assertEqual(self.client.wait(answer["job_id"], timeout_s=300)["state"],
                         "succeeded")

    def test_a_wrong_checksum_or_offset_is_refused(self) -> None:
        location = self.client.tus_create(10, {"tower": "Tus", "segment": "S9", "units": "mm"})
        with self.assertRaises(towerscan.TowerscanError) as caught:
            self.client.request("PATCH", location, expect=(204,), data=b"0123456789", headers={
                "Tus-Resumable": towerscan.TUS_VERSION, "Upload-Offset": "0",
                "Content-Type": "application/offset+octet-stream",
                "Upload-Checksum": "sha256 " + "A" * 43 + "="})
        self.assertEqual(caught.exception.status, 460)
        with self.assertRaises(towerscan.TowerscanError) as caught:
            self.client.tus_patch(location, 4, b"456789")
        self.assertEqual(caught.exception.status, 409)
        self.assertEqual(self.client.tus_offset(location), 0)


if __name__ == "__main__":
    unittest.main()
