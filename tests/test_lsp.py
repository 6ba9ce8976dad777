"""The language server, driven over its protocol: `python -m cpsdsl lsp` as a subprocess,
JSON-RPC with Content-Length framing on its stdin and stdout, as an editor speaks it.

Documents are opened with URIs beside the shipped files (scenarios/NAME.cps), with their
text sent by the client: nothing is written to the repository, and `use kitchen`
resolves to domains/kitchen.cpsd as it does for `cpsdsl check`."""

from __future__ import annotations

import json
import queue
import re
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from cpsdsl import catalog
from cpsdsl.diagnostics import spelling
from cpsdsl.lang.fmt import format_text
from cpsdsl.lang.parse import parser
from conftest import ROOT

pytestmark = pytest.mark.integration

KITCHEN = ROOT / "domains" / "kitchen.cpsd"
BURNER_TEXT = (ROOT / "scenarios" / "burner.cps").read_text(encoding="utf-8")
TIMEOUT_S = 20


class Client:
    """A minimal LSP client: requests wait for their response; notifications are queued."""

    def __init__(self, cwd: Path):
        self.log = cwd / "stderr.txt"  # a file, not a pipe nobody reads that could fill and block the server
        with open(self.log, "wb") as err:
            self.proc = subprocess.Popen([sys.executable, "-m", "cpsdsl", "lsp"], cwd=cwd, stdin=subprocess.PIPE,
                                         stdout=subprocess.PIPE, stderr=err)
        self.messages: queue.Queue = queue.Queue()
        self.notifications: list[dict] = []
        self.last_id = 0
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        out = self.proc.stdout
        while True:
            headers = {}
            while (line := out.readline()) not in (b"\r\n", b""):
                key, _, value = line.decode("ascii").partition(":")
                headers[key.strip().lower()] = value.strip()
            if not line:
                return
            self.messages.put(json.loads(out.read(int(headers["content-length"]))))

    def send(self, message: dict) -> None:
        body = json.dumps({"jsonrpc": "2.0", **message}).encode("utf-8")
        self.proc.stdin.write(b"Content-Length: %d\r\n\r\n" % len(body) + body)
        self.proc.stdin.flush()

    def notify(self, method: str, params) -> None:
        self.send({"method": method, "params": params})

    def request(self, method: str, params):
        self.last_id += 1
        self.send({"id": self.last_id, "method": method, "params": params})
        while True:
            msg = self._next()
            if msg.get("id") == self.last_id and "method" not in msg:
                assert "error" not in msg, msg
                return msg["result"]

    def diagnostics(self, uri: str) -> list[dict]:
        """The next diagnostics published for `uri` (earlier ones were read already)."""
        while True:
            for n in self.notifications:
                if n["method"] == "textDocument/publishDiagnostics" and n["params"]["uri"] == uri:
                    self.notifications.remove(n)
                    return n["params"]["diagnostics"]
            self._next()

    def _next(self) -> dict:
        msg = self.messages.get(timeout=TIMEOUT_S)
        if "method" in msg and "id" in msg:  # a request of the server's: none is needed here
            self.send({"id": msg["id"], "result": None})
        elif "method" in msg:
            self.notifications.append(msg)
        return msg


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    pytest.importorskip("pygls")
    c = Client(tmp_path_factory.mktemp("lsp"))
    result = c.request("initialize", {"processId": None, "rootUri": ROOT.as_uri(), "capabilities": {}})
    caps = result["capabilities"]
    for feature in ("hoverProvider", "completionProvider", "definitionProvider", "documentFormattingProvider"):
        assert caps.get(feature), (feature, caps)
    c.notify("initialized", {})
    yield c
    assert c.request("shutdown", None) is None
    c.notify("exit", None)
    assert c.proc.wait(timeout=TIMEOUT_S) == 0
    c.proc.stdin.close()
    log = c.log.read_text(encoding="utf-8", errors="replace")
    assert "Traceback" not in log and "Error" not in log, log


def open_doc(client: Client, path: Path, text: str) -> str:
    uri = path.as_uri()
    client.notify("textDocument/didOpen",
                  {"textDocument": {"uri": uri, "languageId": "cps", "version": 1, "text": text}})
    return uri


def position(text: str, needle: str, offset: int = 0) -> dict:
    """The 0-based position of `needle` (plus `offset` characters) in `text`."""
    i = text.index(needle) + offset
    return {"line": text.count("\n", 0, i), "character": i - text.rfind("\n", 0, i) - 1}


def test_a_broken_scenario_gets_its_diagnostics_at_the_right_ranges(client):
    text = (BURNER_TEXT.replace("goal cooking(cup)", "goal cooking(cupp)")
            .replace("size (0.55, 0.9)", "size (0.55 0.9)")
            + 'novelty odd "a 😀 in the text" { cupz.mass = 1 }\n')
    uri = open_doc(client, ROOT / "scenarios" / "lsp_broken.cps", text)
    by_message = {d["message"].split("\n")[0]: d for d in client.diagnostics(uri)}
    assert set(by_message) == {"unknown object `cupp`", "unexpected `0.9`",
                               "novelty changes `cupz`, which is not an entity of the scenario"}, by_message

    goal = by_message["unknown object `cupp`"]
    start = position(text, "cupp)")
    assert goal["range"] == {"start": start, "end": {**start, "character": start["character"] + 4}}
    assert goal["severity"] == 1 and goal["source"] == "cpsdsl"
    assert "hint: did you mean `cup`?" in goal["message"]
    syntax = by_message["unexpected `0.9`"]
    start = position(text, "0.9)")
    assert syntax["range"] == {"start": start, "end": {**start, "character": start["character"] + 3}}
    assert "\nexpected " in syntax["message"]
    # columns are UTF-16 code units: the emoji before `cupz` counts twice
    z = by_message["novelty changes `cupz`, which is not an entity of the scenario"]["range"]["start"]
    assert z == {**position(text, "cupz"), "character": position(text, "cupz")["character"] + 1}

    # fixed by a change: the diagnostics are cleared
    client.notify("textDocument/didChange", {"textDocument": {"uri": uri, "version": 2},
                                             "contentChanges": [{"text": BURNER_TEXT}]})
    assert client.diagnostics(uri) == []


def test_an_error_in_a_used_module_is_shown_at_the_use(client, tmp_path):
    (tmp_path / "domains").mkdir()
    module = tmp_path / "domains" / "broken.cpsd"
    module.write_text("domain broken\ntype item\npredicate p(o: item) := lifted(o, 1, 2)\n", encoding="utf-8")
    text = "scenario s\nuse broken\nentity a : item box(0.1, 0.1, 0.1) at (0.5, 0)\ngoal p(a)\n"
    uri = open_doc(client, tmp_path / "s.cps", text)
    (d,) = client.diagnostics(uri)
    assert d["range"]["start"] == position(text, "broken")
    assert "relation `lifted` takes 2 arguments, not 3" in d["message"]
    (related,) = d["relatedInformation"]
    assert related["location"]["uri"] == module.as_uri()
    assert related["location"]["range"]["start"] == {"line": 2, "character": 24}


def test_hover_shows_the_catalog_and_declarations(client):
    text = KITCHEN.read_text(encoding="utf-8")
    uri = open_doc(client, KITCHEN, text)
    assert client.diagnostics(uri) == []
    hover = client.request("textDocument/hover", {"textDocument": {"uri": uri},
                                                  "position": position(text, "near(o, l", 1)})
    assert catalog.RELATIONS["near"].doc in hover["contents"]["value"]
    assert hover["range"]["start"] == position(text, "near(o, l")

    skill = client.request("textDocument/hover", {"textDocument": {"uri": uri},
                                                  "position": position(text, "shake(target", 2)})
    assert catalog.SKILLS["shake"].doc in skill["contents"]["value"]
    unit = client.request("textDocument/hover", {"textDocument": {"uri": uri}, "position": position(text, "cm/s")})
    assert "speed" in unit["contents"]["value"] and "cm/s" in unit["contents"]["value"]
    declared = client.request("textDocument/hover", {"textDocument": {"uri": uri},
                                                     "position": position(text, "covered(c) and lid_of", 2)})
    assert "predicate covered(o: item)" in declared["contents"]["value"]
    parameter = client.request("textDocument/hover", {"textDocument": {"uri": uri},
                                                      "position": position(text, "o, l, 0.05")})
    assert parameter["contents"]["value"].startswith("**parameter** `o: item`")


def test_completion_in_a_goal_offers_the_declared_predicates(client):
    text = BURNER_TEXT.replace("goal cooking(cup)", "goal co")
    uri = open_doc(client, ROOT / "scenarios" / "lsp_complete.cps", text)
    client.diagnostics(uri)
    result = client.request("textDocument/completion", {"textDocument": {"uri": uri},
                                                        "position": position(text, "goal co", 7)})
    labels = {i["label"] for i in result["items"]}
    assert {"cooking", "covered", "at", "lid_of", "pressed"} <= labels
    assert {"cup", "burner", "loc_a", "not"} <= labels
    assert "near" not in labels  # a built-in relation is no goal

    line = client.request("textDocument/completion", {"textDocument": {"uri": uri},
                                                      "position": position(text, "\ngoal", 1)})
    assert {"entity", "goal", "novelty"} <= {i["label"] for i in line["items"]}


def test_definition_goes_into_the_used_module(client):
    uri = open_doc(client, ROOT / "scenarios" / "lsp_definition.cps", BURNER_TEXT)
    client.diagnostics(uri)
    kitchen = KITCHEN.read_text(encoding="utf-8")
    for needle, offset, declaration in [(": lid ", 2, "type lid"), ("goal cooking", 6, "predicate cooking"),
                                        ("pressed(r_btn)", 1, "predicate pressed")]:
        loc = client.request("textDocument/definition", {"textDocument": {"uri": uri},
                                                         "position": position(BURNER_TEXT, needle, offset)})
        assert loc["uri"] == KITCHEN.as_uri()
        start = position(kitchen, declaration, len(declaration.split()[0]) + 1)
        assert loc["range"]["start"] == start, (needle, loc)
    # within the scenario: an entity, and the module itself from `use`
    loc = client.request("textDocument/definition", {"textDocument": {"uri": uri},
                                                     "position": position(BURNER_TEXT, "on cup", 3)})
    assert loc["uri"] == uri and loc["range"]["start"] == position(BURNER_TEXT, "cup    :")
    loc = client.request("textDocument/definition", {"textDocument": {"uri": uri},
                                                     "position": position(BURNER_TEXT, "use kitchen", 5)})
    assert loc["uri"] == KITCHEN.as_uri() and loc["range"]["start"] == position(kitchen, "kitchen\n")


def test_formatting_gives_the_formatters_text(client):
    text = "scenario  messy\nuse kitchen\nentity cup:container cylinder(r=0.035,h=0.08) at (0.5,0)  # c\ngoal  cooking( cup )\n"
    uri = open_doc(client, ROOT / "scenarios" / "lsp_format.cps", text)
    client.diagnostics(uri)
    (edit,) = client.request("textDocument/formatting", {"textDocument": {"uri": uri},
                                                        "options": {"tabSize": 2, "insertSpaces": True}})
    assert edit["range"]["start"] == {"line": 0, "character": 0}
    assert edit["range"]["end"] == {"line": 4, "character": 0}
    assert edit["newText"] == format_text(text)[0]

    broken = open_doc(client, ROOT / "scenarios" / "lsp_format_broken.cps", text + "goal (\n")
    client.diagnostics(broken)
    assert client.request("textDocument/formatting", {"textDocument": {"uri": broken},
                                                      "options": {"tabSize": 2, "insertSpaces": True}}) is None


# ---- the editor files ------------------------------------------------------------------
EDITORS = ROOT / "editors"


def _rules(node):
    """Every rule of a TextMate grammar that matches a pattern."""
    if isinstance(node, dict):
        if "match" in node:
            yield node
        for value in node.values():
            yield from _rules(value)
    elif isinstance(node, list):
        for value in node:
            yield from _rules(value)


def _highlights(rule: dict, text: str, word: str, scope: str) -> bool:
    """Does `rule`, run on `text`, give `word` a scope starting with `scope`?"""
    m = re.search(rule["match"], text)
    if m is None:
        return False
    if m.group(0) == word and rule.get("name", "").startswith(scope):
        return True
    return any(m.group(int(i)) == word and c.get("name", "").startswith(scope)
               for i, c in rule.get("captures", {}).items())


def test_the_textmate_grammar_highlights_every_keyword_and_builtin():
    grammar = json.loads((EDITORS / "textmate" / "cps.tmLanguage.json").read_text(encoding="utf-8"))
    assert grammar["scopeName"] == "source.cps"
    rules = list(_rules(grammar))
    for r in rules:
        re.compile(r["match"])  # the patterns are plain enough for Python's engine as well as Oniguruma's
    words = {w for t in parser().terminals if (w := spelling(t)) and w.isalpha()}  # every keyword of grammar/cps.lark
    assert {"predicate", "latched", "redefine", "static", "of"} <= words
    for word in sorted(words):
        assert any(_highlights(r, word, word, ("keyword", "constant.language")) for r in rules), word
    samples = [(f"{n}(o)", n, "support.function.relation") for n in catalog.RELATIONS]
    samples += [(f"{n}(o) < 1", n, "support.function.measure") for n in catalog.MEASURES]
    samples += [(f"{n}(0.1)", n, "support.type.shape") for n in catalog.SHAPES]
    samples += [(f"controller {n}(target = o)", n, "support.function.skill") for n in catalog.SKILLS]
    samples += [(f"color {n}", n, "support.constant.color") for n in catalog.COLORS]
    samples += [(f"rate = 7.5 {u} in [1, 2]", u, "keyword.other.unit") for u in catalog.UNITS]
    samples += [("# a comment", "# a comment", "comment.line"), ('"a description"', '"a description"', "string"),
                ("x = -1.5e-3", "-1.5e-3", "constant.numeric")]
    for text, word, scope in samples:
        assert any(_highlights(r, text, word, (scope,)) for r in rules), (text, scope)


def test_the_vscode_extension_manifest():
    root = EDITORS / "vscode"
    manifest = json.loads((root / "package.json").read_text(encoding="utf-8"))
    (language,) = manifest["contributes"]["languages"]
    assert set(language["extensions"]) == {".cps", ".cpsd"}
    config = json.loads((root / language["configuration"]).read_text(encoding="utf-8"))
    assert config["comments"]["lineComment"] == "#" and ["(", ")"] in config["brackets"]
    (grammar,) = manifest["contributes"]["grammars"]
    assert grammar["language"] == language["id"]
    assert (root / grammar["path"]).resolve() == (EDITORS / "textmate" / "cps.tmLanguage.json").resolve()
    assert json.loads((root / grammar["path"]).read_text(encoding="utf-8"))["scopeName"] == grammar["scopeName"]
    settings = manifest["contributes"]["configuration"]["properties"]
    assert settings["cpsdsl.server.command"]["default"] == "cpsdsl" and settings["cpsdsl.server.args"]["default"] == ["lsp"]
    assert (root / manifest["main"]).is_file()
    if shutil.which("node"):
        subprocess.run(["node", "--check", str(root / manifest["main"])], check=True)
