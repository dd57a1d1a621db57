"""The physics step as it was before the many-kites refactor (issue 7), frozen at commit 190ef56:
``sim``, ``tether``, ``kite`` and ``wind`` copied unchanged except their imports, so that
``takoage bench`` can time the old and the new step in the same run on the same machine. Not used
by the product."""
