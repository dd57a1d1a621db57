"""Lessons: a sky set from a link, and lesson files a teacher steps a class through.

- ``link``: the query of a lesson link (``?kite=rokkaku&wind=6&lang=ja&panel=simple``) parsed into
  sky and kite settings, with a problem named for each bad value; and the link of a sky.
- ``lesson``: a lesson file (TOML: steps with text for the class in each language, the sky's
  settings and a question), loaded and checked; ``takoage serve --lesson FILE``.

Both are pure (no viser): app.gui.lesson shows them in the panel.
"""

from app.lessons.lesson import Lesson, Step, load, shipped
from app.lessons.link import Link, Problem, link_query, parse

__all__ = ["Lesson", "Link", "Problem", "Step", "link_query", "load", "parse", "shipped"]
