"""The browser GUI: a meshcat viewer with SATI's menus, markers and dialogs (``sati run``)."""

from sati.gui.server import GuiParams, GuiServer
from sati.gui.session_bridge import BridgeParams

__all__ = ["BridgeParams", "GuiParams", "GuiServer"]
