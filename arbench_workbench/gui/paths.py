"""Where the workbench's resources are, found relative to this file (never to the working directory)."""
import os

RESOURCES_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "resources")
ICONS_DIR = os.path.join(RESOURCES_DIR, "icons")


def icon(name: str) -> str:
    """Absolute path of the SVG icon `name` (without extension)."""
    return os.path.join(ICONS_DIR, name + ".svg")
