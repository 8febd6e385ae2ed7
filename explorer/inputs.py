"""The explorer's input checks: every number typed into the page is read by the server from the text as typed, and
every value a browser sends for a control is checked before viser applies it or anything runs; a refused value is
reported in the page next to its control, whose box goes back to the value on screen.

Why text boxes. A viser slider draws a Mantine number box beside it, and that box filters the keystrokes before the
server sees them: it drops every character but digits, one decimal point and a leading ASCII minus, so that ``1e3``
reached the server as 13, ``1e9`` as 19, ``1e308`` as 1308, ``0.8.1`` as 0.81 and ``−0.5`` (a Unicode minus) as 0.5,
and it clamps to the slider's range when it loses focus. So each numeric control is a plain text box with the
control's label and under it a slider whose number box is hidden (HIDE_SLIDER_BOX, a style sheet in the page;
:func:`number_row`), and the text is parsed here (:func:`parse_number`):

* scientific notation (``1e3``, ``7.5E-1``), a leading ``+`` or minus, where the minus may be any of MINUS_SIGNS
  (the Unicode minus U+2212 and its look-alikes); spaces around the number are ignored;
* a comma is refused with its reason (a decimal comma or a thousands separator, both ambiguous), and so is anything
  else that is not one number (``0.8.1``, ``nan``, ``inf``, ``1_000``, an empty box), and a number too large for a
  float;
* then the control's own checks (:meth:`Control.check`): a whole number for an integer control, inside its range
  (explorer.analysis.RANGES).

A text box sends every keystroke; the text is read once typing has paused for TYPING_PAUSE seconds, so that the
"0" and "0." on the way to "0.75" are not taken. Accepted: the slider is set to the value (its callbacks run as for a
drag) and the box shows the value as read. Refused: the reason is written in the note of the control's folder
("**Mach number: '−0.5' refused**, -0.5 is outside 0.05 to 0.88 (...); kept 0.75.") and the box shows the slider's
value again; nothing else changes. A slider only sends values of its range and step; a value from any client that
is not one (a raw websocket client) is refused the same way before viser applies it.
"""
from __future__ import annotations

import asyncio
import logging
import math
import re
import threading
from dataclasses import dataclass
from typing import Any, Callable

log = logging.getLogger("eigenfoil.explorer")

__all__ = ["Control", "InputGuard", "number_row", "parse_number", "show_value", "MINUS_SIGNS", "TYPING_PAUSE",
           "HIDE_SLIDER_BOX", "MAX_TEXT", "BLANK_LABEL"]

TYPING_PAUSE = 0.6  # seconds without a keystroke after which a number box is read
BLANK_LABEL = "\u2009"  # the sliders' label (a thin space): the label is the box's, above
MAX_TEXT = 64  # characters: a longer text is not a number
#: read as a minus sign: U+2212 MINUS SIGN, U+2012 FIGURE DASH, U+2013 EN DASH, U+FE63 SMALL HYPHEN-MINUS,
#: U+FF0D FULLWIDTH HYPHEN-MINUS (what word processors and other keyboards put for "-")
MINUS_SIGNS = "\u2212\u2012\u2013\ufe63\uff0d"
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")  # ASCII digits only
#: A style sheet (added to the page once) that hides the number box viser draws beside each slider: that box
#: rewrites what is typed (module docstring); the text box under the slider takes its place.
HIDE_SLIDER_BOX = ("<style>.mantine-Slider-root ~ .mantine-NumberInput-root, .mantine-Slider-root ~ "
                   "div:has(> .mantine-NumberInput-input) { display: none !important; }</style>")


def parse_number(text: str) -> tuple[float | None, str | None]:
    """The number in a box's text, as typed: (value, None), or (None, the reason it is not one number). See the
    module docstring for what is accepted."""
    if not isinstance(text, str):
        return None, "not text"
    t = text.strip()
    if not t:
        return None, "an empty box"
    if len(t) > MAX_TEXT:
        return None, f"not a number (more than {MAX_TEXT} characters)"
    for m in MINUS_SIGNS:
        t = t.replace(m, "-")
    if "," in t:
        return None, ("a comma is not read: write the decimal point as '.' (0.75, not 0,75) and no thousands "
                      "separators")
    if not _NUMBER.fullmatch(t):
        return None, "not a number (digits with at most one decimal point '.', optionally an exponent: 1e3, 2.5e-1)"
    v = float(t)
    if not math.isfinite(v):
        return None, "too large a number"
    return v, None


def show_value(v, integer: bool = False) -> str:
    """A control's value as its box shows it: whole numbers without a point, others as the shortest text that reads
    back as the same number (what was typed, 0.7512345), but at most 10 significant digits (a computed value such as
    the tuned shift)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return repr(v)
    if integer or (float(v).is_integer() and abs(v) < 1e15):
        return str(int(v))
    text = repr(float(v))
    return text if len(text) <= 13 else f"{v:.10g}"


def number_row(gui, label: str, lo: float, hi: float, step: float, value: float, hint: str | None = None):
    """(slider, text box) of a numeric control in the current folder: the text box labelled ``label``, into which a
    value is typed, and under it the slider (with a blank label, so that it lines up with the box; its own number
    box hidden by HIDE_SLIDER_BOX)."""
    integer = float(step).is_integer() and float(lo).is_integer()
    tip = (f"{lo:g} to {hi:g}" + (", a whole number" if integer else "") + "; 1e3 and a minus sign such as \u2212 "
           "are read, a comma is not" + (f". {hint}" if hint else ""))
    box = gui.add_text(label, show_value(value, integer), hint=tip)
    slider = gui.add_slider(BLANK_LABEL, lo, hi, step, value)
    return slider, box


@dataclass
class Control:
    """A numeric control: its slider, the range it accepts (inclusive), whether it takes whole numbers only, the note
    (markdown handle) where its refusals are written, why the range is what it is, and its text box."""

    handle: Any
    lo: float
    hi: float
    integer: bool
    note: Any
    why: str = ""
    box: Any = None

    def check(self, v) -> str | None:
        """None if the number ``v`` is acceptable, else the reason it is not."""
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return "not a number"
        if not math.isfinite(v):
            return "not a finite number"
        if self.integer and float(v) != int(v):
            return f"{show_value(v)} is not a whole number"
        if not self.lo - 1e-9 <= v <= self.hi + 1e-9:
            return f"{show_value(v)} is outside {self.lo:g} to {self.hi:g}" + (f" ({self.why})" if self.why else "")
        return None

    def label(self) -> str:
        """The control's label as the page shows it (its box's)."""
        return (self.box if self.box is not None else self.handle).label


class InputGuard:
    """Reads the text boxes and checks the client values of the controls (see the module docstring).
    ``on_refused(label, value, reason)`` is called for every refusal (the explorer keeps a list for its tests)."""

    def __init__(self, server, controls: list[Control], choices: list[Any],
                 on_refused: Callable[[str, Any, str], None] | None = None):
        from viser import _messages

        self._messages = _messages
        self.server = server
        self.controls = {c.handle._impl.uuid: c for c in controls}
        self.choices = {h._impl.uuid: h for h in choices}
        self.on_refused = on_refused or (lambda label, value, reason: None)
        self._timers: dict[str, threading.Timer] = {}
        self._lock = threading.Lock()
        server.gui.add_html(HIDE_SLIDER_BOX)
        self.boxes = {c.box._impl.uuid: c for c in controls if c.box is not None}
        for c in controls:
            if c.box is not None:
                c.handle.on_update(lambda e, c=c: self._slider_moved(c))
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

    # -- slider and dropdown values from clients ------------------------------------------------------------------
    def accept(self, message) -> bool:
        """Whether a client's GuiUpdateMessage may be applied (a refusal is reported and the control re-sent)."""
        if "value" not in message.updates:
            return True
        v = message.updates["value"]
        c = self.boxes.get(message.uuid)
        if c is not None:  # a keystroke in a box: read the box once typing has paused
            if not isinstance(v, str):
                self.refuse(c, v, "not text")
                return False
            self._typed(c)
            return True
        c = self.controls.get(message.uuid)
        if c is not None:
            reason = c.check(v)
            if reason is None:
                return True
            self.refuse(c, v, reason)
            self.server.gui._websock_interface.queue_message(
                self._messages.GuiUpdateMessage(message.uuid, {"value": c.handle.value}))
            return False
        h = self.choices.get(message.uuid)
        if h is not None and v not in h.options:
            self.on_refused(h.label, v, "not one of the choices")
            log.warning("refused %r for %s", v, h.label)
            return False
        return True

    def refuse(self, c: Control, v, reason: str) -> None:
        """Report a refused value (typed text or a client's value) next to its control."""
        shown = show_value(c.handle.value, c.integer)
        what = repr(v) if isinstance(v, str) else show_value(v)
        c.note.content = f"**{c.label()}: {what} refused**, {reason}; kept {shown}."
        self.on_refused(c.label(), v, reason)
        log.warning("refused %r for %s: %s", v, c.label(), reason)

    # -- text boxes -----------------------------------------------------------------------------------------------
    def _typed(self, c: Control) -> None:
        """A keystroke in a box (from a client): read the box once typing has paused."""
        uuid = c.handle._impl.uuid
        t = threading.Timer(TYPING_PAUSE, lambda: self.read_box(c))
        t.daemon = True
        with self._lock:
            old = self._timers.pop(uuid, None)
            self._timers[uuid] = t
        if old is not None:
            old.cancel()
        t.start()

    def read_box(self, c: Control) -> bool:
        """Parse the text of a control's box and apply it (or refuse it, module docstring); whether accepted."""
        with self._lock:
            self._timers.pop(c.handle._impl.uuid, None)
        text = c.box.value
        v, reason = parse_number(text)
        if reason is None:
            reason = c.check(v)
        if reason is not None:
            self.refuse(c, text, reason)
            self.show(c)
            return False
        if c.note.content.startswith(f"**{c.label()}:"):  # the folder's last refusal was this control's
            c.note.content = ""
        value = int(round(v)) if c.integer else float(v)
        if c.handle.value != value:
            c.handle.value = value  # its callbacks run (as for a drag)
        self.show(c)
        return True

    def show(self, c: Control) -> None:
        """Make the box show its slider's value."""
        if c.box is not None:
            c.box.value = show_value(c.handle.value, c.integer)

    def _slider_moved(self, c: Control) -> None:
        with self._lock:
            typing = c.handle._impl.uuid in self._timers
        if not typing:  # not while a value typed into the box is still to be read
            self.show(c)

    def pending(self) -> bool:
        """Whether a box is still to be read."""
        with self._lock:
            return bool(self._timers)

    def clear(self, note) -> None:
        """Clear a folder's note (after a value was accepted)."""
        note.content = ""
