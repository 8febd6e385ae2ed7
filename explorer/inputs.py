"""The explorer's input checks: every value a browser sends for a numeric control is checked before viser applies it
or anything runs, and a refused value is reported in the page next to its control, which snaps back.

What a viser client sends. A slider's number box sends each parsable keystroke ("1.5" typed sends 1, then 1.5) and,
when it loses focus, clamps an out-of-range value to the slider's bound and sends that too (1.5 then 0.88 within
about 50 ms). It sends nothing for text that is not a number ("nan", "text": the box is left empty). Hence:

* A value that is not a finite number, not a whole number for an integer control, or outside the control's range
  (explorer.analysis.RANGES) is refused: it never reaches viser's handle or the explorer's callbacks. Its reason is
  written in the note of the control's folder, and after QUIET seconds without a further value the box is sent the
  control's value back (the value of the case or model on screen, or of the one being computed, which the status
  line names).
* The bound that the box sends right after an out-of-range value (within CLAMP_WINDOW seconds) is the client's clamp
  of that value, not a choice: it is refused as well.
* An empty box or a non-number is caught in the page by a small script (CLIENT_SCRIPT, run once per page through an
  HTML element): when the box loses focus it puts the slider's value back and reports the text typed through a
  hidden text control (REPORT_LABEL), so that the server writes the reason in the same note.
"""
from __future__ import annotations

import asyncio
import logging
import math
import threading
import time
from dataclasses import dataclass
from typing import Any, Callable

log = logging.getLogger("eigenfoil.explorer")

__all__ = ["Control", "InputGuard", "CLIENT_SCRIPT", "REPORT_LABEL", "QUIET", "CLAMP_WINDOW"]

QUIET = 0.7  # seconds without a further value from the box before a refused value is snapped back
CLAMP_WINDOW = 1.0  # seconds after an out-of-range value in which the client's clamp to the bound is refused
REPORT_LABEL = "refused input"  # the hidden text control through which the page reports boxes left empty

#: Runs once per page (an <img> whose load fails, in an HTML element): remembers what is typed into a number box
#: and, when the box loses focus empty or holding a non-number, shows the slider's value (aria-valuenow) again
#: without sending it (a rounded copy would change the value) and
#: reports "label|text" through the hidden REPORT_LABEL text control.
CLIENT_SCRIPT = r"""
if (!window.__eigenfoilGuard) { window.__eigenfoilGuard = true;
  const box = (t) => t && t.classList && t.classList.contains('mantine-NumberInput-input');
  const setv = (el, v) => { Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, 'value').set.call(el, v);
                            el.dispatchEvent(new Event('input', {bubbles: true})); };
  const report = () => { const inp = Array.from(document.querySelectorAll('input')).find(
      (i) => i.value.startsWith('SENTINEL')); if (!inp) return null; let el = inp;
    for (let k = 0; k < 6 && el.parentElement; k++) { el = el.parentElement;
      if (Array.from(el.querySelectorAll('label')).some((l) => l.textContent.trim() === 'REPORT')) {
        el.style.display = 'none'; break; } } return inp; };
  setInterval(report, 500);
  document.addEventListener('input', (e) => { if (box(e.target)) e.target.dataset.raw = e.target.value; }, true);
  document.addEventListener('focusout', (e) => { const t = e.target; if (!box(t)) return;
    const raw = (t.dataset.raw || '').trim(); t.dataset.raw = '';
    if (t.value.trim() !== '' && Number.isFinite(Number(t.value.replace(/,/g, '')))) return;
    const row = t.closest('.mantine-Flex-root'); const thumb = row && row.querySelector('[role=slider]');
    let lab = null; let el = row;
    for (let k = 0; el && k < 6; k++) { el = el.parentElement; if (!el) break; const ls = el.querySelectorAll('label');
      if (ls.length === 1) { lab = ls[0]; break; } if (ls.length > 1) break; }
    if (thumb) Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, 'value').set.call(
      t, thumb.getAttribute('aria-valuenow'));
    const inp = report(); if (inp && lab) setv(inp, 'SENTINEL|' + lab.textContent.trim() + '|' + (raw || t.value) + '|' + Date.now());
  }, true);
}
""".replace("REPORT", REPORT_LABEL).replace("SENTINEL", "eigenfoil-report")


@dataclass
class Control:
    """A numeric control: its viser handle, the range it accepts (inclusive), whether it takes whole numbers only,
    the note (markdown handle) where its refusals are written and why the range is what it is."""

    handle: Any
    lo: float
    hi: float
    integer: bool
    note: Any
    why: str = ""

    def check(self, v) -> str | None:
        """None if ``v`` is acceptable, else the reason it is not."""
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return "not a number"
        if not math.isfinite(v):
            return "not a finite number"
        if self.integer and float(v) != int(v):
            return "not a whole number"
        if not self.lo - 1e-9 <= v <= self.hi + 1e-9:
            return f"outside {self.lo:g} to {self.hi:g}" + (f" ({self.why})" if self.why else "")
        return None


class InputGuard:
    """Checks the client values of the controls (see the module docstring). ``on_refused(label, value, reason)`` is
    called for every refusal (the explorer keeps a list for its tests)."""

    def __init__(self, server, controls: list[Control], choices: list[Any],
                 on_refused: Callable[[str, Any, str], None] | None = None):
        from viser import _messages

        self._messages = _messages
        self.server = server
        self.controls = {c.handle._impl.uuid: c for c in controls}
        self.choices = {h._impl.uuid: h for h in choices}
        self.on_refused = on_refused or (lambda label, value, reason: None)
        self._clamp: dict[str, tuple[float, float]] = {}  # uuid -> (bound, until)
        self._timers: dict[str, threading.Timer] = {}
        self._lock = threading.Lock()
        self.report = server.gui.add_text(REPORT_LABEL, "eigenfoil-report")
        self.report.on_update(lambda e: self._on_report(self.report.value))
        server.gui.add_html(f"<img src='data:image/png;base64,' style='display:none' "
                            f"onerror=\"{_attr(CLIENT_SCRIPT)}\">")
        iface = server.gui._websock_interface
        handlers = iface._incoming_handlers.get(_messages.GuiUpdateMessage, [])
        originals = list(handlers)

        async def guarded(client_id, message):
            if self.accept(message):
                for cb in originals:
                    res = cb(client_id, message)
                    if asyncio.iscoroutine(res):
                        await res

        handlers[:] = [guarded]

    def accept(self, message) -> bool:
        """Whether a client's GuiUpdateMessage may be applied (refusals are reported and snapped back)."""
        if "value" not in message.updates:
            return True
        v = message.updates["value"]
        c = self.controls.get(message.uuid)
        if c is not None:
            with self._lock:
                clamp = self._clamp.get(message.uuid)
            if clamp is not None and time.monotonic() < clamp[1] and isinstance(v, (int, float)) and v == clamp[0]:
                self._snap_later(c)  # the client's clamp of the value just refused
                return False
            reason = c.check(v)
            if reason is None:
                if c.note.content:  # the folder's last refusal is no longer what the controls show
                    c.note.content = ""
                with self._lock:
                    self._clamp.pop(message.uuid, None)
                    t = self._timers.pop(message.uuid, None)
                if t is not None:
                    t.cancel()
                return True
            if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and \
                    not c.lo <= v <= c.hi:
                with self._lock:
                    self._clamp[message.uuid] = (c.hi if v > c.hi else c.lo, time.monotonic() + CLAMP_WINDOW)
            self.refuse(c, v, reason)
            return False
        h = self.choices.get(message.uuid)
        if h is not None and v not in h.options:
            self.on_refused(h.label, v, "not one of the choices")
            log.warning("refused %r for %s", v, h.label)
            return False
        return True

    def refuse(self, c: Control, v, reason: str) -> None:
        """Report a refused value next to its control and snap the box back after QUIET seconds."""
        shown = c.handle.value
        c.note.content = (f"**{c.handle.label}: {_show(v)} refused**, {reason}; kept {_show(shown)}.")
        self.on_refused(c.handle.label, v, reason)
        log.warning("refused %r for %s: %s", v, c.handle.label, reason)
        self._snap_later(c)

    def _snap_later(self, c: Control) -> None:
        uuid = c.handle._impl.uuid
        t = threading.Timer(QUIET, lambda: self.snap_back(c))
        t.daemon = True
        with self._lock:
            old = self._timers.pop(uuid, None)
            self._timers[uuid] = t
        if old is not None:
            old.cancel()
        t.start()

    def snap_back(self, c: Control) -> None:
        """Send every client the control's value (its box may show a refused one)."""
        with self._lock:
            self._timers.pop(c.handle._impl.uuid, None)
        self.server.gui._websock_interface.queue_message(
            self._messages.GuiUpdateMessage(c.handle._impl.uuid, {"value": c.handle.value}))

    def pending(self) -> bool:
        """Whether a snap-back is still to be sent."""
        with self._lock:
            return bool(self._timers)

    def _on_report(self, text: str) -> None:
        text = text.partition("|")[2]  # after the sentinel
        label, _, rest = text.partition("|")
        typed = rest.rpartition("|")[0] if "|" in rest else rest
        for c in self.controls.values():
            if c.handle.label == label:
                why = "an empty box" if not typed.strip() else f"{typed!r}, not a number"
                c.note.content = f"**{label}: {why}, refused**; kept {_show(c.handle.value)}."
                self.on_refused(label, typed, "not a number")
                self.snap_back(c)
                return

    def clear(self, note) -> None:
        """Clear a folder's note (after a value was accepted)."""
        note.content = ""


def _show(v) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) and not isinstance(v, bool) else repr(v)


def _attr(js: str) -> str:
    """JavaScript as the value of a double-quoted HTML attribute."""
    return " ".join(js.split()).replace("&", "&amp;").replace('"', "&quot;")
