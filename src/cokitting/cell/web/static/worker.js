// The worker's screen: renders the views the coordinator pushes, sends "done" and the
// worker's say. Every press goes to the coordinator, which judges it and notes the ones it
// ignores (a double press included); the page only keeps quiet about a double press.
"use strict";
(function () {
  const $ = (id) => document.getElementById(id);
  const VERBS = {
    connecting: "Starting…", start: "Ready?", box: "Change the box", pick: "Pick", wait: "Wait",
    finished: "All done", fault: "Stop",
  };
  const FEEDBACK = {
    nothing_to_confirm: "nothing to confirm",
    too_soon: "too soon after the instruction appeared — press again",
  };
  //: A press this soon after an accepted one is taken for the same press, twice (ms).
  const DOUBLE_PRESS_MS = 1000;
  let view = null;        // the latest view
  let connected = false;  // the view stream is up
  let pending = null;     // the token of a press sent and not answered yet
  let accepted = { token: null, at: -Infinity };  // the last press the coordinator took
  let rackReady = false;

  fetch("/api/rack.svg").then((r) => r.text()).then((svg) => {
    $("rack").innerHTML = svg;
    rackReady = true;
    if (view) render(view);
  });

  function say(text) { $("feedback").textContent = text; }

  function render(v) {
    view = v;
    const body = document.body.dataset;
    body.instruction = v.instruction;
    body.token = v.token === null ? "" : String(v.token);
    body.version = String(v.version);
    $("verb").textContent = VERBS[v.instruction] || v.instruction;
    const object = v.instruction === "pick" || v.instruction === "wait" ? (v.object || "") : "";
    $("object").textContent = object;
    $("object").style.setProperty("--fit", String(Math.min(1, 2.3 / Math.max(object.length, 1))));
    $("label").textContent = v.instruction === "pick" ? v.label : (v.instruction === "wait" && v.object ? "next for you" : "");
    $("message").textContent = v.message;
    $("kit").textContent = v.kit > 0 ? `Kit ${v.kit} of ${v.kits}` : "Kit –";
    $("progress-text").textContent = v.total > 0 ? `${v.done} of ${v.total} objects` : "–";
    $("progress-fill").style.width = v.total > 0 ? `${(100 * v.done) / v.total}%` : "0";
    const robot = $("robot");
    robot.className = `robot-pill ${v.robot.state}`;
    robot.textContent = v.robot.state === "picking" && v.robot.object ? `robot: ${v.robot.object}` : `robot ${v.robot.state}`;
    $("done-label").textContent = v.instruction === "start" ? "START" : "DONE";
    if (pending !== null && pending !== v.token) pending = null;
    paintButtons();
    if (rackReady) paintRack(v);
  }

  function paintButtons() {
    const v = view;
    const button = $("done");
    button.disabled = !connected || v === null || v.token === null;
    button.classList.toggle("pending", pending !== null);
    const give = $("give"), take = $("take");
    give.hidden = !v || v.give === null;
    take.hidden = !v || v.take === null;
    give.disabled = take.disabled = !connected;
    if (v && v.take !== null) take.textContent = `I'll take ${v.take}`;
    $("offline").hidden = connected;
    document.body.dataset.connected = String(connected);
  }

  function paintRack(v) {
    const states = new Map(v.objects.map((o) => [o.id, o.state]));
    document.querySelectorAll("#rack .slot").forEach((slot) => {
      const id = slot.dataset.object;
      const state = states.get(id);
      slot.classList.toggle("in-kit", state !== undefined);
      slot.classList.toggle("done", state === "done_human" || state === "done_robot");
      slot.classList.toggle("robot", state === "robot");
      slot.classList.toggle("target", v.instruction === "pick" && v.object === id);
      slot.classList.toggle("next", v.instruction === "wait" && v.object === id);
    });
    const box = document.getElementById("box");
    if (box) box.classList.toggle("target", v.instruction === "box");
    const marker = document.getElementById("robot-marker");
    if (marker && v.robot.marker !== null) {
      const home = marker.querySelector("polygon").points.getItem(0).x;
      marker.setAttribute("transform", `translate(${v.robot.marker - home} 0)`);
    }
  }

  function press() {
    if (!connected) { say("the screen is disconnected: DONE is off until it is back"); return; }
    const now = performance.now();
    const recent = accepted.token !== null && now - accepted.at < DOUBLE_PRESS_MS;
    let token = view ? view.token : null;
    if (token === null && recent) token = accepted.token;  // the same press again: noted so
    // A press again at once, or while the first is on its way, is not worth a word.
    const quiet = recent || (token !== null && token === pending);
    if (token === null) {  // a press names what it confirms: nothing is shown to confirm
      if (!quiet) say(FEEDBACK.nothing_to_confirm);
      return;
    }
    if (token !== null && token !== pending && token !== accepted.token) {
      pending = token;
      $("done").classList.add("pending");
    }
    fetch("/api/done", {
      method: "POST",
      headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ token }),
    })
      .then((r) => r.json())
      .then((answer) => {
        if (answer.result === "accepted") {
          accepted = { token, at: now };
          say("");
        } else if (!quiet && answer.result !== "already_confirmed") {
          say(FEEDBACK[answer.result] || answer.result.replaceAll("_", " "));
        }
      })
      .catch(() => { if (!quiet) say("not sent — press again"); })
      .finally(() => {
        if (pending === token) pending = null;
        if (view) render(view);
      });
  }

  function choose(agent) {
    if (!view || !connected) return;
    const object = agent === "robot" ? view.give : view.take;
    if (object === null) return;
    fetch("/api/choose", {
      method: "POST",
      headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ object, agent }),
    })
      .then((r) => r.json())
      .then((answer) => say(answer.problem ? `not now: ${answer.problem}` : ""))
      .catch(() => say("not sent — try again"));
  }

  $("done").addEventListener("click", (event) => { event.preventDefault(); press(); });
  $("give").addEventListener("click", (event) => { event.preventDefault(); choose("robot"); });
  $("take").addEventListener("click", (event) => { event.preventDefault(); choose("human"); });
  document.addEventListener("keydown", (event) => {
    if (event.repeat) return;
    if (event.code === "Space" || event.code === "Enter" || event.code === "NumpadEnter") {
      event.preventDefault();
      press();
    }
  });
  // A button that kept the focus would be pressed again by the key's release.
  document.addEventListener("keyup", (event) => { if (event.code === "Space") event.preventDefault(); });

  function connect() {
    const source = new EventSource("/api/events");
    source.onopen = () => { connected = true; if (view) paintButtons(); };
    source.onmessage = (event) => {
      connected = true;
      render(JSON.parse(event.data));
    };
    source.onerror = () => {
      connected = false;
      pending = null;
      paintButtons();
    };
  }
  connect();
})();
