"""The lesson in a browser's panel: a lesson link's settings, a lesson file's steps, and the link
of the sky (app.lessons).

- :class:`LessonRun` (one per server, on the ControlPanel): the lesson file being taught (or
  none) and its step; the host moves it, and every browser follows.
- :class:`LessonFolder` (one per browser): the step's title, text and question for the class, the
  host's *Back* / *Next*, and *Copy a link to this sky*.
- :func:`apply_link`: a lesson link opened by a browser — its sky if it is the host's, its panel
  (language, simple or full) for anyone; a bad value is a note in that page, never a broken sky.
"""

from __future__ import annotations

import json
import threading
from typing import TYPE_CHECKING, Any

from app.gui.notes import notify
from app.lessons import Lesson, Link, Problem, link_query
from app.lessons import parse as parse_link

if TYPE_CHECKING:
    from app.gui.browser import BrowserPanel
    from app.gui.panel import ControlPanel


class LessonRun:
    """The lesson file the class follows (None: none) and its step index; thread-safe."""

    def __init__(self, lesson: Lesson | None = None) -> None:
        self.lesson = lesson
        self.index = 0
        self._lock = threading.Lock()

    @property
    def step(self) -> Any:
        """The current step (app.lessons.Step), or None without a lesson."""
        with self._lock:
            return None if self.lesson is None else self.lesson.steps[self.index]

    def move(self, by: int) -> bool:
        """Go ``by`` steps on (negative: back), within the lesson; whether the step changed."""
        with self._lock:
            if self.lesson is None:
                return False
            new = max(0, min(len(self.lesson.steps) - 1, self.index + by))
            moved = new != self.index
            self.index = new
            return moved


def apply_sky(control: ControlPanel, link: Link, cid: int | None) -> None:
    """Set the sky and browser ``cid``'s own kite from ``link`` (the host's call: the sky is the
    controller's to change). Each setting is applied on its own, so a refused one (a dt bound, a
    kite the sky cannot hold) leaves the others."""
    world = control.world
    for key, value in link.sky.items():
        world.configure(**{key: value})
    if link.kite:
        index = world.own_kite(cid) if cid is not None else 0
        if index is not None:
            world.configure(kite_index=index, by=cid, **link.kite)
    control.nudge()


def problem_text(t: Any, p: Problem) -> str:
    """One refused link parameter in ``t``'s words."""
    return t(f"lesson.problem.{p.code}", name=p.name, value=p.value, allowed=p.allowed)


def apply_link(panel: BrowserPanel, query: str) -> Link:
    """What browser ``panel`` was opened with (its address's query): language and panel mode
    for anyone; the sky and its kite only for the host (a pupil's link cannot change the class's
    sky: it is told so). Every bad value is named in a note; returns the parsed link."""
    link = parse_link(query)
    if link.empty:
        return link
    control = panel.owner
    if link.lang:
        panel.set_language(link.lang)
    t = panel.t
    if link.panel:
        panel.set_mode(link.panel)
    if link.light is not None:
        panel.ask_light(link.light)
    said: list[str] = [problem_text(t, p) for p in link.problems]
    if link.sky or link.kite:
        if control.classroom.may_control(panel.cid):
            try:
                apply_sky(control, link, panel.cid)
            except (ValueError, PermissionError) as e:
                said.append(t("lesson.note.not_applied", reason=control.error_text(e, t)))
        else:
            said.append(t("lesson.note.not_host"))
    panel.link_notes = said  # what this browser was told of its link (kept for a look later)
    if said:
        notify(panel.client, t("lesson.note.title"), "  \n".join(said), error=bool(link.problems))
    return link


class LessonFolder:
    """The lesson at the top of one browser's panel (build it inside a folder)."""

    def __init__(self, panel: BrowserPanel) -> None:
        self.panel = panel
        g = panel.client.gui
        t = panel.t
        h = panel.h
        h["lesson_text"] = g.add_markdown("")
        h["lesson_moves"] = g.add_button_group(
            t("lesson.moves"), (t("lesson.back"), t("lesson.next"))
        )
        h["lesson_link"] = g.add_text(t("lesson.link"), "", hint=t("lesson.link_hint"))
        h["lesson_copy"] = g.add_button(t("lesson.copy"))
        h["lesson_moves"].on_click(lambda e: None if panel._quiet(e) else self._move())
        h["lesson_copy"].on_click(lambda e: None if panel._quiet(e) else self.copy_link())

    def _move(self) -> None:
        panel = self.panel
        control = panel.owner
        t = panel.t
        if not control.classroom.may_control(panel.cid):
            notify(panel.client, t("panel.notes.spectating"), t("panel.notes.host_only"))
            return
        back = panel.h["lesson_moves"].value == t("lesson.back")
        if control.lesson.move(-1 if back else 1):
            step = control.lesson.step
            try:
                apply_sky(control, step.sky, panel.cid)
            except (ValueError, PermissionError) as e:
                notify(panel.client, t("lesson.note.title"), control.error_text(e, t), error=True)
            control.refresh_lessons()

    def link(self) -> str:
        """The query of a link to the sky as it is now (this browser's own kite's settings)."""
        control = self.panel.owner
        snap = control.world.snapshot()
        index = control.world.own_kite(self.panel.cid)
        view = snap.kites[index if index is not None and index < len(snap.kites) else 0]
        sky = control.world.settings  # the sky as set (a snapshot may be a block behind)
        return link_query(sky, view.settings, self.panel.t.lang, self.panel.mode)

    def copy_link(self) -> None:
        """Put the link into the text box and try the browser's clipboard (which only a secure
        page or localhost allows: the box is there to copy by hand on a school network)."""
        query = self.link()
        panel = self.panel
        js = (
            "(function(){var u=location.origin+location.pathname+'?'+" + json.dumps(query) + ";"
            "try{navigator.clipboard.writeText(u);}catch(e){}})();"
        )
        panel.run_js(js)
        panel._set("lesson_link", "?" + query)
        t = panel.t
        notify(panel.client, t("lesson.note.title"), t("lesson.note.copied"))

    def refresh(self) -> None:
        """The step's words (or the lesson's absence) and who may move it."""
        panel = self.panel
        control = panel.owner
        t = panel.t
        run = control.lesson
        host = control.classroom.may_control(panel.cid)
        lesson, step = run.lesson, run.step
        if lesson is None or step is None:
            text = t("lesson.none")
        else:
            lang = t.lang
            parts = [
                t(
                    "lesson.head",
                    lesson=lesson.say(lang),
                    n=run.index + 1,
                    total=len(lesson.steps),
                ),
                f"### {step.say('title', lang)}",
                step.say("text", lang),
            ]
            question = step.say("question", lang)
            if question:
                parts.append(t("lesson.question", question=question))
            text = "\n\n".join(parts)
        panel._show("lesson_text", "content", text)
        panel._show("lesson_moves", "visible", host and lesson is not None)
        panel._show("lesson_copy", "visible", host)
        panel._show("lesson_link", "visible", host)
