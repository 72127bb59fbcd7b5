"use strict";
// headstart teleop: the replay viewer's page in live mode (src/io/replay_viewer.html) plus this
// script, which talks to `headstart teleop` over a WebSocket (JSON messages, README "Driving the
// robot yourself") and redraws the viewer with every update. Keys come from the server's hello.
(function () {
  const header = document.querySelector("header");
  const panel = document.createElement("div");
  panel.id = "teleop";
  panel.style.cssText = "padding:4px 12px 6px;display:flex;gap:18px;flex-wrap:wrap;align-items:baseline;";
  panel.innerHTML =
    '<span id="teleop-connection" class="meta">connecting&hellip;<\/span>' +
    '<span id="teleop-tally"><\/span>' +
    '<span id="teleop-keys"><\/span>' +
    '<span id="teleop-message" class="meta"><\/span>';
  header.insertAdjacentElement("afterend", panel);
  const $ = function (id) { return document.getElementById(id); };

  // What tests and scripts can read (the browser test does; nothing else depends on it).
  const live = {
    connected: false, closed: false, hello: null, state: null, episodeEnds: [], errors: [],
    viewerStarts: 0,
    send: function (message) { socket.send(typeof message === "string" ? message : JSON.stringify(message)); },
  };
  window.headstartTeleop = live;

  let viewer = null, shownEpisode = -1, pending = null, endUntil = 0, heldKey = "";
  const keyOf = {};  // key -> action name

  function showReplay(replay, episode) {
    if (!replay) return;
    const sameEpisode = viewer && episode === shownEpisode;
    const options = viewer ? { speed: viewer.speed, layers: viewer.layers() } : {};
    options.noDecisions = "no decision yet: press a key (" + (live.hello && live.hello.pacing === "realtime" ? "hold it" : "one decision per press") + ")";
    // The same episode goes on: play the new frames from where the viewer is.
    if (sameEpisode) { options.frame = viewer.frame; options.playing = true; } else { options.frame = 0; }
    if (viewer) viewer.stop();
    try {
      viewer = window.headstartStartViewer(replay, options);
    } catch (e) {
      viewer = null;
      message("cannot draw the update: " + e.message, true);
      return;
    }
    window.headstartViewer = viewer;
    shownEpisode = episode;
    live.viewerStarts++;
  }

  function tally(s) {
    const held = s.held ? " \u00b7 holding " + s.held : "";
    $("teleop-tally").textContent = "episode " + s.episode + ", decision " + s.decision +
      " \u00b7 recorded " + s.recorded + " episodes, " + s.recorded_goals + " goals" + held;
  }
  function message(text, error) {
    const box = $("teleop-message");
    box.textContent = text;
    box.style.color = error ? "#ff6b6b" : "";
  }

  function applyState(s) {
    live.state = s;
    tally(s);
    showReplay(s.replay, s.episode);
  }
  // After an episode ended its last frames play out before the next episode is shown.
  setInterval(function () {
    if (!pending) return;
    if (viewer && viewer.playing && performance.now() < endUntil) return;
    const s = pending;
    pending = null;
    applyState(s);
  }, 100);

  function onMessage(data) {
    let m;
    try { m = JSON.parse(data); } catch (e) { message("the server sent something that is not JSON", true); return; }
    if (m.type === "hello") {
      live.hello = m;
      const parts = [];
      for (const k of m.keys) {
        keyOf[k.key] = k.action;
        parts.push("<kbd>" + k.key + "<\/kbd> " + k.action.replace(/_/g, " "));
      }
      const how = m.pacing === "turn"
        ? "turn-based: one decision per key press"
        : "real time: hold a key to act" + (m.actions.indexOf("stop") >= 0 ? ", released = stop" : ", released = the world waits");
      $("teleop-keys").innerHTML = parts.join(" \u00b7 ") + ' <span class="meta">(' + how + ", " +
        m.decision_period_s + " s per decision; " + m.robot + ")<\/span>";
      applyState(m.state);
    } else if (m.type === "state") {
      if (pending || (viewer && performance.now() < endUntil && m.episode !== shownEpisode)) pending = m;
      else applyState(m);
    } else if (m.type === "episode_end") {
      live.episodeEnds.push(m);
      const how = m.goals > 0 ? "goal!" : m.terminal ? "the ball went out" : "time is up";
      message("episode " + m.episode + ": " + how + " (" + m.decisions + " decisions, return " +
              Number(m.return).toPrecision(3) + ")" + (m.recorded ? ", recorded" : ", NOT recorded"), !m.recorded);
      showReplay(m.replay, m.episode);
      endUntil = performance.now() + 3000;
    } else if (m.type === "error") {
      live.errors.push(m.message);
      message(m.message, true);
    }
  }

  const socket = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws");
  socket.addEventListener("open", function () {
    live.connected = true;
    $("teleop-connection").textContent = "connected";
  });
  socket.addEventListener("message", function (ev) { onMessage(ev.data); });
  socket.addEventListener("close", function (ev) {
    // A refused handshake (HTTP 409 while another page drives) reaches a page only as a close
    // before any open: the browser hides the answer's text.
    const never = !live.connected;
    live.connected = false; live.closed = true;
    $("teleop-connection").textContent = never
      ? "not connected: another page is driving the robot (one at a time), or the server has " +
        "stopped; reload this page once that page is closed"
      : "disconnected" + (ev.reason ? ": " + ev.reason : "") + " (reload the page to drive again)";
    $("teleop-connection").style.color = "#ff6b6b";
  });

  function sendKey(key, down, repeat) {
    if (socket.readyState !== WebSocket.OPEN) return;
    socket.send(JSON.stringify({ type: "key", key: key, down: down, repeat: repeat }));
  }
  document.addEventListener("keydown", function (ev) {
    if (ev.ctrlKey || ev.altKey || ev.metaKey) return;
    const key = ev.key.toLowerCase();
    if (!(key in keyOf)) return;
    ev.preventDefault();
    if (!ev.repeat) heldKey = key;
    sendKey(key, true, ev.repeat);
  });
  document.addEventListener("keyup", function (ev) {
    const key = ev.key.toLowerCase();
    if (!(key in keyOf)) return;
    if (heldKey === key) heldKey = "";
    sendKey(key, false, false);
  });
  // Leaving the page with a key down must not leave the robot walking.
  window.addEventListener("blur", function () { if (heldKey) { sendKey(heldKey, false, false); heldKey = ""; } });
})();
