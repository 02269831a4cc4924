// Selecting a program item highlights the protocol text it was read from (its recorded source
// spans, the sentence records that name it, and, underlined, the words its values were read from)
// and opens its value origins. Plain buttons, so the keyboard works as it does for any button.
(function () {
  "use strict";

  function quoted(path) {
    return '"' + path.replace(/["\\]/g, "\\$&") + '"';
  }

  function clear() {
    document.querySelectorAll(".hl, .hl-sent, .hl-value").forEach(function (el) {
      el.classList.remove("hl", "hl-sent", "hl-value");
    });
    document.querySelectorAll('button.pick[aria-pressed="true"]').forEach(function (b) {
      b.setAttribute("aria-pressed", "false");
      var item = b.closest(".item");
      if (item) item.classList.remove("selected");
    });
  }

  function select(button) {
    var wasPressed = button.getAttribute("aria-pressed") === "true";
    clear();
    if (wasPressed) {
      announce("Selection cleared");
      return;
    }
    var path = button.dataset.path;
    button.setAttribute("aria-pressed", "true");
    var item = button.closest(".item");
    if (item) item.classList.add("selected");
    var spans = document.querySelectorAll(".seg[data-items~=" + quoted(path) + "]");
    var sentences = document.querySelectorAll(".sent[data-items~=" + quoted(path) + "]");
    spans.forEach(function (el) { el.classList.add("hl"); });
    document.querySelectorAll(".seg[data-values~=" + quoted(path) + "]").forEach(function (el) {
      el.classList.add("hl-value");
    });
    sentences.forEach(function (el) { el.classList.add("hl-sent"); });
    var first = spans[0] || sentences[0];
    if (first) first.scrollIntoView({ block: "nearest" });
    var origins = document.getElementById(button.getAttribute("aria-controls"));
    if (origins) origins.open = true;
    var n = spans.length || sentences.length;
    announce(button.textContent.trim() + ": " + (n ? n + " passage" + (n === 1 ? "" : "s") +
      " of the protocol highlighted" : "no source text recorded"));
  }

  function announce(message) {
    var live = document.getElementById("announce");
    if (live) live.textContent = message;
  }

  document.addEventListener("click", function (event) {
    var button = event.target.closest("button.pick");
    if (button) select(button);
  });
  document.addEventListener("keydown", function (event) {
    if (event.key === "Escape" && document.querySelector('button.pick[aria-pressed="true"]')) {
      clear();
      announce("Selection cleared");
    }
  });
})();
