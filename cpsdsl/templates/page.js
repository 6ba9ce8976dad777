// Sort a table by the column whose header is clicked (again: the other way round).
// A cell's data-sort, when it has one, is the number it sorts by; otherwise its text.
document.querySelectorAll("table.sortable th").forEach(function (th, col) {
  th.addEventListener("click", function () {
    var body = th.closest("table").tBodies[0], up = th.getAttribute("aria-sort") !== "ascending";
    th.parentNode.querySelectorAll("th").forEach(function (h) { h.removeAttribute("aria-sort"); });
    th.setAttribute("aria-sort", up ? "ascending" : "descending");
    var key = function (tr) {
      var td = tr.cells[col], n = td.getAttribute("data-sort");
      return n === null ? td.textContent.trim() : parseFloat(n);
    };
    Array.from(body.rows).sort(function (a, b) {
      var x = key(a), y = key(b), c = typeof x === "number" && typeof y === "number" ? x - y : String(x).localeCompare(String(y));
      return up ? c : -c;
    }).forEach(function (tr) { body.appendChild(tr); });
  });
});

// A link to a closed episode (the timeline's bars) opens it.
function openTarget() {
  var t = location.hash && document.getElementById(location.hash.slice(1));
  if (t && t.tagName === "DETAILS") t.open = true;
}
window.addEventListener("hashchange", openTarget);
openTarget();
