"""The language server answers every request, and never with a Python traceback (issue 24):
documents it was never sent, URIs that are not `file:`, FIFOs and oversized files, positions
that are negative, huge or past the end.  Over the real protocol, as tests/test_lsp.py speaks it."""

from __future__ import annotations

import os
import queue
import time

import pytest

from cpsdsl import catalog
from cpsdsl.lsp import MAX_DOCUMENT_BYTES
from conftest import ROOT
from test_lsp import KITCHEN, TIMEOUT_S, Client, open_doc, position

pytestmark = pytest.mark.unit

SCENARIO = KITCHEN.read_text(encoding="utf-8")
FORMATTING = {"tabSize": 2, "insertSpaces": True}


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    pytest.importorskip("pygls")
    c = Client(tmp_path_factory.mktemp("lsp-hardening"))
    c.request("initialize", {"processId": None, "rootUri": ROOT.as_uri(), "capabilities": {}})
    c.notify("initialized", {})
    yield c
    assert c.request("shutdown", None) is None
    c.notify("exit", None)
    assert c.proc.wait(timeout=TIMEOUT_S) == 0
    c.proc.stdin.close()


def reply(c: Client, method: str, params) -> dict:
    """The whole response to one request (its result or its error); fails if none comes."""
    c.last_id += 1
    c.send({"id": c.last_id, "method": method, "params": params})
    end = time.monotonic() + TIMEOUT_S
    while time.monotonic() < end:
        try:
            msg = c._next()
        except queue.Empty:
            break
        if msg.get("id") == c.last_id and "method" not in msg:
            assert "Traceback" not in str(msg) and "traceback" not in str(msg.get("error", {}).get("data")), msg
            return msg
    pytest.fail(f"no reply to {method} {params} within {TIMEOUT_S} s")


def requests(uri: str, pos: dict) -> list[tuple[str, dict]]:
    doc = {"textDocument": {"uri": uri}}
    return [("textDocument/hover", {**doc, "position": pos}), ("textDocument/definition", {**doc, "position": pos}),
            ("textDocument/completion", {**doc, "position": pos}),
            ("textDocument/formatting", {**doc, "options": FORMATTING})]


def test_a_never_opened_document_is_read_only_from_a_regular_file(server, tmp_path):
    real = tmp_path / "real.cpsd"
    real.write_text(SCENARIO)
    fifo = tmp_path / "fifo.cps"
    os.mkfifo(fifo)
    big = tmp_path / "big.cps"
    big.write_text(SCENARIO + "#" * MAX_DOCUMENT_BYTES + "\n")
    latin = tmp_path / "latin.cps"
    latin.write_bytes(SCENARIO.encode() + b"# \xff\n")
    at = position(SCENARIO, "near(o, l", 1)
    hover = reply(server, "textDocument/hover", {"textDocument": {"uri": real.as_uri()}, "position": at})
    assert catalog.RELATIONS["near"].doc in hover["result"]["contents"]["value"]  # a regular file is read
    for uri in (f"http://example.com{real}", f"https://example.com{real}", f"untitled:{real}",
                f"vscode-remote://x{real}",
                (tmp_path / "missing.cps").as_uri(), tmp_path.as_uri(), fifo.as_uri(), big.as_uri(), latin.as_uri(),
                "file:///dev/zero", "not a uri", ""):
        for method, params in requests(uri, at):
            msg = reply(server, method, params)
            assert "error" not in msg, (uri, method, msg)
            assert msg["result"] in (None, {"isIncomplete": False, "items": []}), (uri, method, msg)


def test_a_position_that_is_no_position_gets_a_reply(server, tmp_path):
    uri = open_doc(server, tmp_path / "open.cpsd", SCENARIO)
    for pos in ({"line": -1, "character": 0}, {"line": 0, "character": -5}, {"line": 2**31, "character": 0},
                {"line": 2**40, "character": 2**40}, {"line": "one", "character": 0}, {"line": 0}, None):
        for method, params in requests(uri, pos)[:3]:
            msg = reply(server, method, params)
            assert msg["error"]["code"] == -32602 and "invalid params" in msg["error"]["message"], (pos, msg)
            assert not msg["error"].get("data"), msg
    for pos in ({"line": 10**6, "character": 5}, {"line": 0, "character": 10**6}, {"line": 2**31 - 1, "character": 0}):
        for method, params in requests(uri, pos)[:3]:
            assert "error" not in reply(server, method, params), (pos, method)
    at = position(SCENARIO, "near(o, l", 1)
    hover = reply(server, "textDocument/hover", {"textDocument": {"uri": uri}, "position": at})
    assert catalog.RELATIONS["near"].doc in hover["result"]["contents"]["value"]  # and the server still serves


def test_an_opened_document_with_another_scheme_is_not_a_local_file(server, tmp_path):
    """Its text is the client's; its URI's path is not read, nor its folder searched for `use`."""
    (tmp_path / "secret.cpsd").write_text("domain secret\ntype secret_type\n")
    uri = f"http://example.com{tmp_path}/doc.cps"
    text = "scenario probe\nuse secret\n"
    server.notify("textDocument/didOpen", {"textDocument": {"uri": uri, "languageId": "cps", "version": 1,
                                                            "text": text}})
    diagnostics = server.diagnostics(uri)
    assert any("secret" in d["message"] for d in diagnostics), diagnostics  # not found: the folder is not its
    for change in ("textDocument/didChange", "textDocument/didSave"):  # of a document never opened: no reply due
        server.notify(change, {"textDocument": {"uri": (tmp_path / "never.cps").as_uri(), "version": 2},
                               "contentChanges": [{"text": "scenario x\n"}]})
    assert "error" not in reply(server, "textDocument/hover",
                                {"textDocument": {"uri": uri}, "position": {"line": 0, "character": 1}})
