// The supervisor's screen: the live plan drawn here from the view's chart data, the
// indices so far, the robot link (its own event), a question about a robot pick, the events.
"use strict";
(function () {
  const $ = (id) => document.getElementById(id);
  const SVG = "http://www.w3.org/2000/svg";
  let latest = null;      // the latest supervisor view
  let receivedAt = 0;     // when it came (performance.now(), ms)
  // When each plan was first drawn (Date.now(), ms): what the benchmark reads.
  window.cokitGanttPaints = [];
  const fmt = (value, digits) => (value === null || value === undefined ? "–" : value.toFixed(digits));
  const live = () => latest !== null && ["box", "pick", "wait"].includes(latest.worker.instruction);
  const elapsed = () => latest.now + (performance.now() - receivedAt) / 1000;

  function element(name, attributes, parent) {
    const node = document.createElementNS(SVG, name);
    Object.entries(attributes).forEach(([key, value]) => node.setAttribute(key, String(value)));
    if (parent) parent.appendChild(node);
    return node;
  }

  // The chart: a lane per agent over time, and under it the rack position of each pick.
  const W = 1000, LEFT = 70, RIGHT = 14, LANE = 34, TOP = 8, GAP = 26, RACK = 120;
  let chart = null;       // what is drawn: {scale, now line, late blocks}

  function drawChart(view) {
    const c = view.chart;
    const end = Math.max(c.now, ...c.blocks.map((b) => b.end), 1);
    const span = end * 1.05;
    const x = (t) => LEFT + ((W - LEFT - RIGHT) * t) / span;
    const lanes = { human: TOP, robot: TOP + LANE + 6 };
    const rackTop = TOP + 2 * LANE + 6 + GAP;
    const y = (position) => rackTop + RACK * (1 - position / c.rack_length);
    const height = rackTop + RACK + 24;
    const svg = element("svg", { viewBox: `0 0 ${W} ${height}`, role: "img", "aria-label": c.title });
    element("text", { x: LEFT, y: height - 2 }, svg).textContent = c.title;
    for (const [agent, top] of Object.entries(lanes)) {
      element("rect", { class: "lane", x: LEFT, y: top, width: W - LEFT - RIGHT, height: LANE }, svg);
      element("text", { x: 4, y: top + LANE / 2 + 4 }, svg).textContent = agent === "human" ? "worker" : "robot";
    }
    element("line", { class: "axis", x1: LEFT, y1: rackTop, x2: LEFT, y2: rackTop + RACK }, svg);
    element("text", { x: 4, y: rackTop + 10 }, svg).textContent = `x ${c.rack_length} m`;
    element("text", { x: 4, y: rackTop + RACK }, svg).textContent = "x 0";
    const step = Math.max(1, Math.ceil(span / 10));
    for (let t = 0; t <= span; t += step) {
      const tick = element("g", { class: "tick" }, svg);
      element("line", { x1: x(t), y1: rackTop + RACK, x2: x(t), y2: rackTop + RACK + 4 }, tick);
      element("text", { x: x(t) - 4, y: rackTop + RACK + 15 }, tick).textContent = `${t}`;
    }
    const late = [];
    for (const b of c.blocks) {
      const drawnEnd = b.state === "under_way" ? Math.max(b.end, c.now) : b.end;
      const top = lanes[b.agent];
      const rect = element("rect", {
        class: `block ${b.agent} state-${b.state}`, x: x(b.start), y: top + 2,
        width: Math.max(x(drawnEnd) - x(b.start), 1), height: LANE - 4, rx: 3,
      }, svg);
      const label = b.object === null ? "box" : b.object + (b.state === "done" ? " ✓" : b.state === "under_way" ? " …" : "");
      element("text", {
        class: `block-label${b.state === "planned" ? "" : " grey"}`, x: x(b.start) + 3, y: top + LANE / 2 + 4,
      }, svg).textContent = label;
      const along = [rect];
      if (b.x !== null) {
        along.push(element("rect", {
          class: `block ${b.agent} state-${b.state}`, x: x(b.start), y: y(b.x) - 3,
          width: Math.max(x(drawnEnd) - x(b.start), 1), height: 6,
        }, svg));
      }
      along.forEach((r) => { r.dataset.object = b.object === null ? "box" : b.object; });
      if (b.state === "under_way") along.forEach((r) => late.push({ rect: r, block: b }));
    }
    const now = element("line", { class: "now", x1: x(c.now), y1: TOP, x2: x(c.now), y2: rackTop + RACK }, svg);
    $("gantt").replaceChildren(svg);
    chart = { x, now, late, span };
  }

  // Between changes, the line of now moves on, and a late task with it.
  function moveNow() {
    if (chart === null || !live()) return;
    const t = Math.min(elapsed(), chart.span);
    const at = chart.x(t);
    chart.now.setAttribute("x1", at);
    chart.now.setAttribute("x2", at);
    chart.late.forEach(({ rect, block }) => {
      if (t > block.end) rect.setAttribute("width", Math.max(at - chart.x(block.start), 1));
    });
  }

  function cells(tr, values) {
    values.forEach((value) => { const td = document.createElement("td"); td.textContent = value; tr.appendChild(td); });
  }

  // How far the worker is from nominal, as the plans' learned durations have it so far.
  function renderLearned(learned) {
    const table = $("learned");
    if (learned === null || learned === undefined) {
      $("durations").textContent = "plans use the station's nominal durations";
      table.hidden = true;
      return;
    }
    const pace = learned.slower_percent;
    const against = Math.abs(pace) < 0.05 ? "at nominal" :
      `${Math.abs(pace).toFixed(1)} % ${pace > 0 ? "slower" : "faster"} than nominal`;
    const drift = learned.drift_percent_per_hour;
    $("durations").textContent = `plans use learned durations: ${learned.worker} ${against} ` +
      `over ${learned.picks} pick(s), drift ${drift >= 0 ? "+" : ""}${drift.toFixed(1)} %/h`;
    const body = table.querySelector("tbody");
    body.innerHTML = "";
    learned.objects.forEach((o) => {
      const tr = document.createElement("tr");
      cells(tr, [o.object, fmt(o.nominal, 1), fmt(o.learned, 1), o.picks]);
      body.appendChild(tr);
    });
    table.hidden = learned.objects.length === 0;
  }

  function list(id, lines) {
    $(id).replaceChildren(...lines.map((line) => { const li = document.createElement("li"); li.textContent = line; return li; }));
  }

  let drawnPlan = null;
  function render(s) {
    latest = s;
    receivedAt = performance.now();
    const w = s.worker;
    $("title").textContent = `CoKitting cell — ${s.station}` + (w.run !== null ? `, run ${w.run}` : "");
    $("title").title = `driven by ${s.owner}`;
    $("summary").textContent = `${s.mode} mode, α = ${s.alpha} · kit ${w.kit} of ${w.kits} · ${w.done}/${w.total} objects` +
      (s.robot_available ? "" : " · planned without the robot");
    $("worker").textContent = `${w.instruction}${w.object ? " " + w.object : ""} — ${w.message}`;
    renderLearned(s.learned);
    $("plan-info").textContent = s.plan_number === null ? "" :
      `#${s.plan_number} · ${s.plan_cause} · ${s.plan_status} · ${fmt(s.plan_solve_ms, 1)} ms`;
    const body = document.querySelector("#indices tbody");
    body.replaceChildren();
    s.kits_done.forEach((k) => {
      const tr = document.createElement("tr");
      cells(tr, [k.kit, k.objects, fmt(k.duration, 1), k.human_picks, fmt(60 * k.productivity, 2), fmt(k.strain, 2), fmt(k.cost, 3)]);
      body.appendChild(tr);
    });
    if (live() && w.kit > s.kits_done.length) {  // the kit under way, so far
      const tr = document.createElement("tr");
      tr.id = "current";
      tr.className = "current";
      const byHuman = w.objects.filter((o) => o.state === "done_human").length;
      cells(tr, [`${w.kit} (now)`, `${w.done} of ${w.total}`, fmt(elapsed(), 1), byHuman, "", "", ""]);
      body.appendChild(tr);
    }
    $("Lambda").textContent = s.productivity === null ? "–" : fmt(60 * s.productivity, 2);
    $("E").textContent = fmt(s.strain, 2);
    $("Delta").textContent = fmt(s.cost, 3);
    list("events", s.events.slice().reverse());
    const q = s.question;
    $("question").hidden = q === null;
    if (q !== null) {
      $("question-object").textContent = q.object;
      $("question-job").textContent = String(q.job);
      $("question-reason").textContent = q.reason + (q.required ? "." : ": it may still report how the pick ended.");
    }
    if (s.chart.blocks.length > 0) {
      drawChart(s);
      const key = `${w.kit}/${s.plan_number}`;
      if (key !== drawnPlan) {
        drawnPlan = key;
        requestAnimationFrame(() => requestAnimationFrame(() => {
          window.cokitGanttPaints.push({ kit: w.kit - 1, plan: s.plan_number, at: Date.now() });
        }));
      }
    }
  }

  function renderLink(l) {
    const robot = $("robot");
    robot.className = `robot-pill ${l.state}`;
    robot.textContent = `robot ${l.state}` + (l.object ? ` ${l.object}` : "") +
      (l.x !== null ? ` @ x=${l.x.toFixed(2)} m` : "");
    $("link").textContent = (l.connected ? `connected (protocol version ${l.version})` : `down: ${l.problem}`) +
      ` · ${l.refused_lines} refused line(s)` +
      (l.held ? ` · pick ${l.held} held back` : "") + (l.holding ? " · waiting above the box" : "") +
      (l.declining ? ` · the controller refuses ${l.declining} (${l.declined_picks} refusal(s))` : "");
    list("refused", l.last_refused.slice(-5));
  }

  function answer(placed) {
    if (latest === null || latest.question === null) return;
    fetch("/api/supervisor/resolve", {
      method: "POST",
      headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ job: latest.question.job, placed }),
    })
      .then((r) => r.json())
      .then((a) => { $("question-answer").textContent = a.problem; })
      .catch(() => { $("question-answer").textContent = "not sent — try again"; });
  }
  $("placed").addEventListener("click", () => answer(true));
  $("not-placed").addEventListener("click", () => answer(false));

  setInterval(() => {
    const row = document.getElementById("current");
    if (row && live()) row.children[2].textContent = fmt(elapsed(), 1);
    moveNow();
  }, 500);

  const source = new EventSource("/api/supervisor/events");
  source.addEventListener("supervisor", (event) => render(JSON.parse(event.data)));
  source.addEventListener("link", (event) => renderLink(JSON.parse(event.data)));
})();
