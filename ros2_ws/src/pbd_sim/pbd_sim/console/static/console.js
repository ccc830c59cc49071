// The teaching console page: renders the server's snapshot (pushed by server-sent
// events on /events) and sends the instructor's actions to the JSON API. The page keeps
// only the block this tab has selected; everything else comes from the server, so every
// open tab shows the same state. The same choice of a block, then a place (or a drag)
// is a move while demonstrating and a correction while judging the robot's execution.
"use strict";

const MAIN_ATTRIBUTES = ["background_color", "bounding_color", "outside_shape", "inside_shape", "size"];
const ANSWER_LABELS = {yes: "Yes", no: "No", mistake: "Mistake", intended: "Intended", skip: "Skip"};
let state = null;
let selected = null;   // block id chosen in this tab, waiting for a place

const $ = (id) => document.getElementById(id);

function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") node.className = v;
    else if (k === "text") node.textContent = v;
    else if (k.startsWith("on")) node.addEventListener(k.slice(2), v);
    else node.setAttribute(k, v);
  }
  for (const c of children) node.append(c);
  return node;
}

function say(text, kind) {
  const m = $("message");
  m.textContent = text;
  m.className = kind;
}

async function post(action, body) {
  let reply;
  try {
    const r = await fetch("/api/" + action, {method: "POST", headers: {"Content-Type": "application/json"},
                                              body: JSON.stringify(body || {})});
    reply = await r.json();
  } catch (err) {
    say("the console does not answer: " + err, "error");
    return false;
  }
  if (reply.ok) say(reply.message, "info"); else say(reply.error, "error");
  return reply.ok;
}

function pct(x) { return x === null || x === undefined ? "-" : (100 * x).toFixed(0) + " %"; }
function num(x) { return x === null || x === undefined ? "-" : x.toFixed(3); }

function attrText(obj) {
  const main = el("div", {class: "main-attrs"});
  for (const a of MAIN_ATTRIBUTES) {
    const v = obj.attributes[a];
    const s = el("span", {"data-attr": a, title: a});
    if (a.endsWith("color")) s.append(el("span", {class: "swatch " + v}), " ");
    s.append(a.replace("_", " ") + ": " + v);
    main.append(s);
  }
  const noise = Object.keys(obj.attributes).filter((a) => !MAIN_ATTRIBUTES.includes(a))
    .map((a) => a + "=" + obj.attributes[a]).join(" ");
  return [main, el("div", {class: "noise", text: noise})];
}

function chooseBlock(id) {
  if (!state || !(state.can.move || state.can.correct)) { say("no demonstration in progress: press New scene", "error"); return; }
  selected = selected === id ? null : id;
  render();
}

async function choosePlace(id) {
  if (!selected) { say("choose a block first, then the place it belongs on", "error"); return; }
  const block = selected;
  selected = null;
  render();
  if (state.can.move) await post("move", {block: block, place: id});
  else await post("correct", {execution_id: state.scene.correcting, block: block, place: id});
}

function whereText(scene, b) {
  if (scene.is_demonstration) return b.on ? "on " + b.on : "";
  if (!scene.correcting) return "";
  return "robot: " + (b.on || "stays") + (b.corrected ? "; belongs on " + b.corrected : "");
}

function renderScene(s) {
  const scene = s.scene;
  $("scene-id").textContent = scene ? scene.scene_id + (scene.is_demonstration ? " (your demonstration)" :
                                                        scene.correcting ? " (robot's execution " + scene.correcting + ")" : "") : "";
  if (s.image) $("scene-img").src = "/image/" + s.image + ".png";
  const spots = $("hotspots"), blocks = $("blocks"), places = $("places");
  spots.replaceChildren(); blocks.replaceChildren(); places.replaceChildren();
  if (!scene) return;
  const active = scene.is_demonstration || Boolean(scene.correcting);   // blocks can be chosen
  if (selected && !(active && scene.blocks.some((b) => b.id === selected))) selected = null;
  const [w, h] = s.image_size || [0, 0];
  for (const b of scene.blocks) {
    const movable = scene.is_demonstration ? !b.on : Boolean(scene.correcting);
    const card = el("div", {class: "card block" + (b.id === selected ? " selected" : "") +
                                   (scene.is_demonstration && b.on ? " placed" : ""),
                            "data-id": b.id, "data-attributes": JSON.stringify(b.attributes),
                            draggable: movable ? "true" : "false",
                            onclick: () => chooseBlock(b.id),
                            ondragstart: (e) => { e.dataTransfer.setData("text/plain", b.id); }},
                    el("div", {class: "title", text: b.id}), ...attrText(b),
                    el("div", {class: "where" + (b.corrected ? " corrected" : ""), text: whereText(scene, b)}));
    blocks.append(card);
    if (b.pixel && w && movable) {
      spots.append(el("button", {class: "spot block" + (b.id === selected ? " selected" : ""), type: "button",
                                 "data-id": b.id, title: b.id,
                                 style: `left:${100 * b.pixel[0] / w}%;top:${100 * b.pixel[1] / h}%`,
                                 onclick: () => chooseBlock(b.id)}));
    }
  }
  for (const q of scene.places) {
    const drop = {ondragover: (e) => e.preventDefault(),
                  ondrop: (e) => { e.preventDefault(); selected = e.dataTransfer.getData("text/plain"); choosePlace(q.id); }};
    places.append(el("div", {class: "card place", "data-id": q.id, "data-attributes": JSON.stringify(q.attributes),
                             onclick: () => choosePlace(q.id), ...drop},
                     el("div", {class: "title", text: q.id}), ...attrText(q),
                     el("div", {class: "where", text: q.holds.length ? "holds " + q.holds.join(", ") : ""})));
    if (q.pixel && w && active) {
      spots.append(el("button", {class: "spot place", type: "button", "data-id": q.id, title: q.id,
                                 style: `left:${100 * q.pixel[0] / w}%;top:${100 * q.pixel[1] / h}%`,
                                 onclick: () => choosePlace(q.id), ...drop}));
    }
  }
  $("moves").replaceChildren(...s.moves.map((m) => el("li", {"data-block": m.block, "data-place": m.place,
                                                             text: m.block + " \u2192 " + m.place})));
  $("selection").textContent = selected ? "selected " + selected + ": now choose a place" : "";
}

function renderModel(s) {
  const m = s.model;
  $("demos").textContent = m ? String(m.demonstrations) : "0";
  $("train").textContent = m ? pct(m.train_accuracy) : "-";
  $("test").textContent = m ? pct(m.test_accuracy) : "-";
  $("strategy").textContent = m ? m.strategy + " (model " + m.revision + ")" +
    (m.open_question_id ? "; waits for your answer to " + m.open_question_id : "") : "-";
  $("subset").tBodies[0].replaceChildren(...(m ? m.subset : []).map((f) =>
    el("tr", {"data-feature": f.feature}, el("td", {text: f.feature}), el("td", {text: num(f.score)}))));
  $("tree").textContent = m && m.tree ? m.tree : "(no model yet)";
  const alts = m ? m.alternatives : [];
  $("alternatives").replaceChildren(...(alts.length ? alts.map((a) => el("li", {text: a.join(", ") || "(empty)"}))
                                                     : [el("li", {text: "(none reported)"})]));
  const p = s.proposal;
  $("proposal").replaceChildren(p
    ? el("div", {}, el("div", {text: p.scene_id + (p.demonstrated ? " (demonstrated)" : p.used ? " (loaded, not demonstrated yet)" : " (next scene)")}),
         el("div", {class: "noise", text: "blocks: " + p.blocks.map((b) => b.id + " " + MAIN_ATTRIBUTES.map((a) => b.attributes[a]).join("/")).join("; ")}))
    : "(no proposal)");
}

function correctionsView(e) {
  const corrections = Object.entries(e.corrections || {});
  return el("div", {class: "corrections"},
    el("div", {class: "noise", text: "Misplaced blocks? Drag one (or click it, then its place) to where it belongs, then press Wrong."}),
    el("ul", {id: "corrections"}, ...corrections.map(([b, q]) => el("li", {"data-block": b, "data-place": q, text: b + " belongs on " + q}))),
    corrections.length ? el("button", {id: "clear-corrections", type: "button",
                                       onclick: () => post("clear_corrections", {execution_id: e.execution_id})}, "Clear corrections") : "");
}

function execView(e, current) {
  const rows = e.placements.map((p) => el("tr", {"data-block": p.block_id, "data-place": p.place_id || ""},
    el("td", {text: p.block_id}), el("td", {text: "\u2192 " + (p.place_id || "(stays)")}),
    el("td", {text: "confidence " + num(p.confidence)}), el("td", {text: p.decision + (p.error ? " (" + p.error + ")" : "")}),
    el("td", {class: "corrected", text: (e.corrections || {})[p.block_id] ? "belongs on " + e.corrections[p.block_id] : ""})));
  const verdict = e.verdict
    ? el("div", {class: "verdict " + (e.verdict.correct ? "correct" : "wrong"), text: "judged " + (e.verdict.correct ? "correct" : "wrong") + (e.verdict.comment ? ": " + e.verdict.comment : "")})
    : el("div", {class: "judge"}, correctionsView(e),
         el("button", {id: "judge-correct", type: "button", onclick: () => post("judge", {execution_id: e.execution_id, correct: true, comment: "judged on the console"})}, "Correct"), " ",
         el("button", {id: "judge-wrong", type: "button", onclick: () => post("judge", {execution_id: e.execution_id, correct: false, comment: "judged on the console"})}, "Wrong"));
  const pic = (key, caption) => el("figure", {}, key ? el("img", {src: "/image/" + key + ".png", alt: caption}) : el("div", {text: "(no picture)"}),
                                   el("figcaption", {text: caption}));
  return el("div", {id: current ? "current-execution" : "", "data-execution": e.execution_id,
                    "data-scene": JSON.stringify(e.scene)},
    el("div", {}, el("b", {class: "exec-id", text: e.execution_id}), " in scene " + e.scene_id + " with model " + e.model_revision + ": " + e.message),
    el("div", {class: "exec-pictures"}, pic(e.before, "before"), pic(e.after, "after")),
    el("table", {class: "placements"}, ...rows), verdict);
}

function renderExecutions(s) {
  const ex = s.executions;
  if (!ex.length) { $("execution").replaceChildren("(no execution yet)"); $("history").replaceChildren(); return; }
  const shown = ex.find((e) => e.execution_id === s.pending_execution) || ex[0];
  $("execution").replaceChildren(execView(shown, true));
  $("history").replaceChildren(...ex.filter((e) => e !== shown).map((e) =>
    el("li", {"data-execution": e.execution_id}, e.execution_id + " (model " + e.model_revision + "): ",
       el("span", {class: "verdict " + (e.verdict ? (e.verdict.correct ? "correct" : "wrong") : ""),
                   text: e.verdict ? (e.verdict.correct ? "correct" : "wrong") : "not judged"}))));
}

function progressText(p) {
  const where = p.place_id ? p.block_id + " \u2192 " + p.place_id : p.block_id + " stays";
  return "Executing " + p.execution_id + ": block " + p.index + " of " + p.total + ", " + where +
         " (" + p.phase + ")" + (p.stopping ? ", stopping after this block" : "");
}

function renderProgress(s) {
  const p = s.progress, line = $("progress");
  line.className = p ? "running" : "none";
  line.dataset.index = p ? String(p.index) : "";
  line.textContent = p ? progressText(p) : "(the robot is not moving)";
}

function renderQuestion(s) {
  const q = s.question, box = $("question");
  box.dataset.question = q ? q.question_id : "";
  if (!q) { box.className = "none"; box.replaceChildren("(nothing now)"); return; }
  box.className = "open " + q.kind;
  box.replaceChildren(el("div", {class: "question-text", text: q.text}),
    el("div", {class: "noise", text: q.question_id + ": " + q.reason}),
    el("div", {class: "answers"}, ...q.answers.map((a) => el("button", {
      id: "answer-" + a, type: "button", "data-answer": a,
      onclick: () => post("answer", {question_id: q.question_id, answer: a})}, ANSWER_LABELS[a] || a))));
}

function placementView(p) {
  return el("li", {class: "placement" + (p.retracted ? " retracted" : "") + (p.suspected ? " suspected" : ""),
                   "data-block": p.block_id, "data-place": p.place_id},
    p.block_id + " \u2192 " + (p.place_id || "?"),
    p.suspected ? el("span", {class: "suspect", text: " suspected: the rest says " + (p.suggested_place_id || "no place") +
                                                     " (confidence " + pct(p.confidence) + ")"}) : "",
    p.answer ? el("span", {class: "answer", text: " (you said: " + p.answer + ")"}) : "");
}

function demonstrationView(d) {
  const restore = d.retracted;
  return el("li", {class: "demonstration" + (d.retracted ? " retracted" : ""), "data-demonstration": d.demonstration_id},
    el("span", {class: "demo-title"}, el("b", {text: d.demonstration_id}), " by " + (d.instructor || "-")),
    el("button", {class: restore ? "restore" : "retract", type: "button",
                  onclick: () => post("retract", {demonstration_id: d.demonstration_id, block: "", restore: restore})},
       restore ? "Restore" : "Retract"),
    el("ul", {class: "placements"}, ...d.placements.map(placementView)));
}

function renderHistory(s) {
  const demos = s.demonstration_history;
  $("demonstrations").replaceChildren(...(demos.length ? demos.map(demonstrationView)
                                                       : [el("li", {class: "none", text: "(none yet)"})]));
}

// What the robot sees: the camera frame, a box per object found, each attribute as read.
// A reading of low confidence (the server marks it: page_view.LOW_CONFIDENCE) is marked
// "?" and in colour, its box too, so that a person looks at it.
// The readings below the console's low_confidence are said in a sentence by the Finish
// button (the server writes it: page_view.uncertain_warning), before the person finishes.
function renderSeen(s) {
  const seen = s.seen, boxes = $("boxes"), list = $("seen"), note = $("seen-note");
  const warning = $("uncertain");
  boxes.replaceChildren(); list.replaceChildren();
  warning.textContent = seen ? seen.warning : "";
  warning.hidden = !(seen && seen.warning);
  if (!seen) { note.textContent = "(no camera frame yet)"; return; }
  $("camera-img").src = "/camera/" + seen.frame + ".jpg";
  const [w, h] = seen.size;
  note.textContent = seen.read ? seen.objects.length + " objects read in this frame"
                               : "(this frame is not read yet: is the perception node running?)";
  for (const o of seen.objects) {
    const [cx, cy, sx, sy] = o.box;
    boxes.append(el("div", {class: "box " + o.kind + (o.low ? " low" : ""), "data-id": o.id, title: o.id,
                            style: `left:${100 * (cx - sx / 2) / w}%;top:${100 * (cy - sy / 2) / h}%;` +
                                   `width:${100 * sx / w}%;height:${100 * sy / h}%`},
                    el("span", {text: o.id + (o.low ? " ?" : "")})));
    const readings = o.readings.map((r) => el("span", {class: "reading" + (r.low ? " low" : ""),
                                                       "data-attribute": r.attribute,
                                                       title: r.low ? "low confidence: maybe " + r.runner_up : "",
                                                       text: `${r.attribute} ${r.value} ${(100 * r.score).toFixed(0)}%` +
                                                             (r.low ? " ? (low confidence)" : "")}));
    list.append(el("li", {class: o.low ? "low" : "", "data-id": o.id},
                   el("b", {text: o.id + " "}), ...readings));
  }
}

function render() {
  const s = state;
  if (!s) return;
  document.body.dataset.version = String(s.version);
  document.body.dataset.phase = s.phase;
  $("phase").textContent = s.phase_text;
  renderScene(s);
  renderSeen(s);
  renderQuestion(s);
  renderModel(s);
  renderProgress(s);
  renderExecutions(s);
  renderHistory(s);
  // Buttons stay enabled: a press at the wrong moment gets the server's explanation.
}

function connect() {
  const events = new EventSource("/events");
  events.addEventListener("state", (e) => { state = JSON.parse(e.data); render(); });
  events.onopen = () => { $("connection").textContent = "live"; $("connection").className = "badge live"; };
  events.onerror = () => { $("connection").textContent = "reconnecting..."; $("connection").className = "badge lost"; };
}

document.addEventListener("DOMContentLoaded", () => {
  $("undo").addEventListener("click", () => post("undo"));
  $("finish").addEventListener("click", () => post("finish"));
  $("new-scene").addEventListener("click", () => post("new_scene"));
  $("stop").addEventListener("click", () => post("stop"));
  connect();
});
