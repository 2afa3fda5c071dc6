/* PLOC Lab docs: a stepper over the frames of an animation, for a teacher to drive.

   Markup (written by docs/tools/stepper.py into docs/generated/steppers/NAME.md):
     <div class="ploc-stepper" data-fps="1.5"> <img alt="label of frame 1" src="..."> ... </div>
   Each <img> is one frame and its alt text the frame's label. Without JavaScript the first frame
   shows. With it: previous, play/pause, next, a slider, the frame's label and count, and keys
   when the stepper has focus (click it or Tab to it):
     ← / →  previous / next    space  play / pause    Home / End  first / last    f  full screen
   A link opens a stepper at frame K (from 1) with #NAME=K, e.g. lesson.html#window-teaching=5.
   Everything is in the page (no fetch), so it works from file:// as well as from a server. This
   file is inlined into every snippet; a second copy on a page only initialises new steppers. */
(function () {
  "use strict";
  if (window.plocStepper) { window.plocStepper.initAll(); return; }

  function button(bar, text, title, action) {
    var b = document.createElement("button");
    b.type = "button";
    b.className = "ploc-stepper-button";
    b.textContent = text;
    b.title = title;
    b.setAttribute("aria-label", title);
    b.addEventListener("click", function (e) { e.preventDefault(); action(); });
    bar.appendChild(b);
    return b;
  }

  function init(root) {
    if (root.hasAttribute("data-ready")) return;
    var frames = Array.prototype.slice.call(root.querySelectorAll("img"));
    if (!frames.length) return;
    root.setAttribute("data-ready", "");
    root.tabIndex = 0;
    var fps = parseFloat(root.getAttribute("data-fps")) || 1.5;
    var index = 0, timer = null;

    var label = document.createElement("div");
    label.className = "ploc-stepper-label";
    label.setAttribute("aria-live", "polite");
    var bar = document.createElement("div");
    bar.className = "ploc-stepper-bar";
    var prev = button(bar, "\u25C0 prev", "previous step (\u2190)", function () { stop(); go(index - 1); });
    var play = button(bar, "\u25B6 play", "play / pause (space)", toggle);
    var next = button(bar, "next \u25B6", "next step (\u2192)", function () { stop(); go(index + 1); });
    var slider = document.createElement("input");
    slider.type = "range";
    slider.min = "0";
    slider.max = String(frames.length - 1);
    slider.value = "0";
    slider.className = "ploc-stepper-slider";
    slider.setAttribute("aria-label", "step");
    slider.addEventListener("input", function () { stop(); go(parseInt(slider.value, 10)); });
    bar.appendChild(slider);
    var count = document.createElement("span");
    count.className = "ploc-stepper-count";
    bar.appendChild(count);
    button(bar, "full screen", "full screen (f)", fullscreen);
    root.insertBefore(label, root.firstChild);
    root.appendChild(bar);

    function show(i) {
      frames.forEach(function (f, j) { f.classList.toggle("ploc-current", j === i); });
      // Load the next frames now, so stepping or playing never waits for one.
      for (var k = i + 1; k < Math.min(frames.length, i + 3); k++) frames[k].loading = "eager";
    }
    function go(i) {
      index = Math.max(0, Math.min(frames.length - 1, i));
      show(index);
      slider.value = String(index);
      label.textContent = frames[index].alt;
      count.textContent = (index + 1) + " / " + frames.length;
      prev.disabled = index === 0;
      next.disabled = index === frames.length - 1;
    }
    function stop() {
      if (timer !== null) { clearInterval(timer); timer = null; }
      play.textContent = "\u25B6 play";
    }
    function toggle() {
      if (timer !== null) { stop(); return; }
      if (index === frames.length - 1) go(0);
      play.textContent = "\u23F8 pause";
      timer = setInterval(function () {
        if (index >= frames.length - 1) { stop(); return; }
        go(index + 1);
      }, 1000 / fps);
    }
    function fullscreen() {
      if (document.fullscreenElement) { document.exitFullscreen(); }
      else if (root.requestFullscreen) { root.requestFullscreen(); }
    }
    root.addEventListener("keydown", function (e) {
      if (e.target !== root && e.target.tagName !== "BUTTON") return;  // the slider handles its own keys
      var keys = {
        ArrowLeft: function () { stop(); go(index - 1); }, ArrowRight: function () { stop(); go(index + 1); },
        Home: function () { stop(); go(0); }, End: function () { stop(); go(frames.length - 1); },
        " ": toggle, f: fullscreen
      };
      var action = keys[e.key];
      if (!action || e.ctrlKey || e.metaKey || e.altKey) return;
      e.preventDefault();
      e.stopPropagation();  // the theme's own shortcuts (f opens search) stay out of the stepper
      action();
    });
    frames.forEach(function (f) { f.addEventListener("click", function () { root.focus(); }); });
    root.plocGo = go;  // for tests and for a page that wants to open at a given step
    // A link may open a stepper at a frame: page.html#NAME=K (frames counted from 1, as shown).
    var start = new RegExp("(?:^#|&)" + (root.getAttribute("data-name") || "-") + "=(\\d+)").exec(location.hash);
    go(start ? parseInt(start[1], 10) - 1 : 0);
  }

  window.plocStepper = {
    initAll: function () {
      Array.prototype.forEach.call(document.querySelectorAll(".ploc-stepper"), init);
    }
  };
  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", window.plocStepper.initAll);
  } else {
    window.plocStepper.initAll();
  }
})();
