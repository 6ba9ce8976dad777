// The VS Code client of `cpsdsl lsp`.  VS Code starts a language server only from an
// extension's code, so this is the least of it: run the configured command and hand it
// the .cps and .cpsd documents.  Everything else (diagnostics, hover, completion,
// definitions, formatting) is the server's.
const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

function activate() {
  const config = vscode.workspace.getConfiguration("cpsdsl.server");
  const server = { command: config.get("command"), args: config.get("args") };
  client = new LanguageClient("cpsdsl", "cpsdsl", { run: server, debug: server }, {
    documentSelector: [{ scheme: "file", language: "cps" }, { scheme: "untitled", language: "cps" }],
  });
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
