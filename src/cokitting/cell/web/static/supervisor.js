// The supervisor's screen: the live plan, the indices so far, the robot link, the events.
"use strict";
(function () {
  const $ = (id) => document.getElementById(id);
  let ganttKey = null;
  let ganttLoading = false;
  let ganttWanted = false;
  let latest = null;      // the latest view
  let receivedAt = 0;     // when it came (performance.now(), ms)
  const fmt = (value, digits) => (value === null || value === undefined ? "–" : value.toFixed(digits));
  const live = () => latest !== null && ["box", "pick", "wait"].includes(latest.worker.instruction);
  const elapsed = () => latest.now + (performance.now() - receivedAt) / 1000;

  function refreshGantt() {
    if (ganttLoading) { ganttWanted = true; return; }
    ganttLoading = true;
    fetch("/api/gantt.svg", { cache: "no-store" })
      .then((r) => r.text())
      .then((svg) => { $("gantt").innerHTML = svg; })
      .finally(() => {
        ganttLoading = false;
        if (ganttWanted) { ganttWanted = false; refreshGantt(); }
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

  function render(s) {
    latest = s;
    receivedAt = performance.now();
    const w = s.worker;
    $("title").textContent = `CoKitting cell — ${s.station}` + (w.run !== null ? `, run ${w.run}` : "");
    $("summary").textContent = `${s.mode} mode, α = ${s.alpha} · kit ${w.kit} of ${w.kits} · ${w.done}/${w.total} objects`;
    const robot = $("robot");
    robot.className = `robot-pill ${w.robot.state}`;
    robot.textContent = `robot ${w.robot.state}` + (w.robot.object ? ` ${w.robot.object}` : "") +
      (w.robot.x !== null ? ` @ x=${w.robot.x.toFixed(2)} m` : "");
    $("worker").textContent = `${w.instruction}${w.object ? " " + w.object : ""} — ${w.message}`;
    renderLearned(s.learned);
    $("plan-info").textContent = s.plan_number === null ? "" :
      `#${s.plan_number} · ${s.plan_cause} · ${s.plan_status} · ${fmt(s.plan_solve_ms, 1)} ms`;
    $("link").textContent = (w.robot.connected ? "connected" : `down: ${s.link_problem}`) + ` · ${s.refused_lines} refused line(s)` +
      (w.robot.held ? ` · pick ${w.robot.held} held back (interlock)` : "");
    $("refused").innerHTML = "";
    s.last_refused.slice(-5).forEach((line) => {
      const li = document.createElement("li"); li.textContent = line; $("refused").appendChild(li);
    });
    const body = document.querySelector("#indices tbody");
    body.innerHTML = "";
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
    $("events").innerHTML = "";
    s.events.slice().reverse().forEach((line) => {
      const li = document.createElement("li"); li.textContent = line; $("events").appendChild(li);
    });
    const key = `${w.kit}/${s.plan_number}/${w.done}/${w.instruction}/${w.robot.object}`;
    if (key !== ganttKey) { ganttKey = key; refreshGantt(); }
  }

  // Between changes, the kit's time goes on and the chart's line of now moves.
  setInterval(() => {
    const row = document.getElementById("current");
    if (row && live()) row.children[2].textContent = fmt(elapsed(), 1);
  }, 500);
  setInterval(() => { if (live() && document.visibilityState === "visible") refreshGantt(); }, 5000);

  const source = new EventSource("/api/supervisor/events");
  source.onmessage = (event) => render(JSON.parse(event.data));
})();
