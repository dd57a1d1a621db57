"""What a panel's own folder shares (the *Data out* and *Record and replay* folders): the browser
it belongs to, its words, its widgets registered under a prefix in the panel's handles, and
updates sent only when they change."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from app.i18n import Words

if TYPE_CHECKING:
    from app.gui.browser import BrowserPanel


class PanelFolder:
    """A folder of ``panel``'s, built inside it in the panel's language (a new language builds a
    new folder). A subclass sets :attr:`KEY`, its own fields in :meth:`setup`, and builds its
    widgets into :attr:`h` in ``_build``, wires them in ``_wire`` and shows its state in
    ``refresh``; they are registered in ``panel.h`` as KEY + name."""

    KEY = ""
    """Prefix of this folder's widgets in the panel's handles ("data_", "replay_")."""

    def __init__(self, panel: BrowserPanel) -> None:
        self.panel = panel
        #: This browser's words, as the widgets were built.
        self.t: Words = panel.t
        self.client = panel.client
        self.cid = panel.cid
        self.h: dict[str, Any] = {}
        self._shown: dict[tuple[str, str], Any] = {}
        self.setup()
        self._build()
        panel.h.update({self.KEY + k: v for k, v in self.h.items()})
        self._wire()
        self.refresh()

    def setup(self) -> None:
        """The subclass's own fields, before its widgets are built."""

    def _build(self) -> None:
        raise NotImplementedError

    def _wire(self) -> None:
        raise NotImplementedError

    def refresh(self) -> None:
        raise NotImplementedError

    def _show(self, key: str, attr: str, value: Any) -> None:
        """Send ``value`` only when it differs from what this browser was last sent."""
        if self._shown.get((key, attr)) == value:
            return
        setattr(self.h[key], attr, value)
        self._shown[(key, attr)] = value
