"""View providers: how ARBench objects are drawn in the 3D view and shown in the tree.

- A frame (part, feature, grasp or task frame) is a triad at its global Placement: red x, green y,
  blue z, each `AxisLength` mm long with a cone at its tip, and its label (while it or its part is
  selected or hovered, see labels.py). A stale frame (it lost its
  sub-element on a recompute) is drawn dashed and magenta, with "(stale)" after its label. A grasp frame
  also has a grey arrow coming in along its Approach direction.
- A task is an arrow from its moving frame to its fixed frame, coloured by task kind.
- A symmetry has no geometry; it shows in the tree with its icon.

`attach(obj, kind)` is what the core calls when it creates an object while the GUI is up.
"""
from __future__ import annotations

import FreeCAD

from arbench_workbench.gui import paths

FRAME_ICONS = {
    "part_frame": "PartFrame",
    "feature_frame": "FeatureFrame",
    "grasp_frame": "GraspFrame",
    "task_frame": "TaskFrame",
}
TASK_ICONS = {"insert": "InsertTask", "place": "PlaceTask", "screw": "ScrewTask"}
TASK_COLOURS = {"insert": (1.0, 0.8, 0.0), "place": (0.0, 0.8, 0.9), "screw": (0.9, 0.2, 0.9)}
AXIS_COLOURS = ((0.9, 0.1, 0.1), (0.1, 0.75, 0.1), (0.15, 0.3, 1.0))
LABEL_COLOUR = (1.0, 0.92, 0.55)  # readable on FreeCAD's dark-to-light blue background
LABEL_STALE = (1.0, 0.0, 1.0)
STALE_COLOUR = (1.0, 0.0, 1.0)  # magenta: stands out on grey parts and differs from every axis colour
APPROACH_COLOUR = (0.55, 0.55, 0.6)
STALE_PATTERN = 0x0F0F  # dashed
SOLID_PATTERN = 0xFFFF
DISPLAY_MODE = "Default"


def attach(obj, kind: str) -> None:
    """Give `obj` (an ARBench object of `kind`) the view provider that draws it; no-op without a view."""
    vobj = getattr(obj, "ViewObject", None)
    if vobj is None:
        return
    if kind in FRAME_ICONS:
        proxy = ViewProviderFrame(vobj, kind)
    elif kind == "task":
        proxy = ViewProviderTask(vobj)
    elif kind == "symmetry":
        proxy = ViewProviderSymmetry(vobj)
    else:
        raise ValueError("ARBench: no view provider for object kind {!r} ({})".format(kind, obj.Name))
    if not hasattr(proxy, "root"):
        _late_attach(vobj, proxy)


def _late_attach(vobj, proxy) -> None:
    """Draw a view that existed before it got its proxy (a document annotated headless): FreeCAD only
    calls attach() for a proxy set at creation, and the view still lists the display modes it had then."""
    proxy.attach(vobj)
    if DISPLAY_MODE not in vobj.getEnumerationsOfProperty("DisplayMode"):
        quietly(vobj, "DisplayMode", lambda: setattr(vobj, "DisplayMode", [DISPLAY_MODE]))
    if vobj.DisplayMode != DISPLAY_MODE:
        quietly(vobj, "DisplayMode", lambda: setattr(vobj, "DisplayMode", DISPLAY_MODE))
    if vobj.Visibility:  # showing again selects the (new) display mode's node
        quietly(vobj, "Visibility", lambda: setattr(vobj, "Visibility", False))
        quietly(vobj, "Visibility", lambda: setattr(vobj, "Visibility", True))


def quietly(vobj, prop: str, write) -> None:
    """Run `write` (a write of view property `prop`) without marking the document modified: drawing the
    annotations of a document just opened changes nothing the user made. FreeCAD 0.20 marks the document
    modified on any view property write, even of the same value, unless the property has NoModify."""
    try:
        had = "NoModify" in vobj.getPropertyStatus(prop)
    except (AttributeError, ValueError):  # no property status API: write plainly
        write()
        return
    if not had:
        vobj.setPropertyStatus(prop, "NoModify")
    try:
        write()
    finally:
        if not had:
            vobj.setPropertyStatus(prop, "-NoModify")


def is_ours(proxy) -> bool:
    """True for a view provider proxy of this module (FreeCAD 0.20 reports a missing proxy as 0)."""
    return isinstance(proxy, _ViewProviderBase)


def task_kind(obj) -> str:
    """'insert', 'place' or 'screw' for a task object."""
    kind = str(getattr(obj, "TaskType", "")).lower()
    return kind if kind in TASK_ICONS else "insert"


def _is_geo_feature(obj) -> bool:
    # A GeoFeature's own view provider already applies its Placement to our nodes: don't apply it twice.
    return obj.isDerivedFrom("App::GeoFeature")


class _ViewProviderBase:
    """Shared plumbing: proxy registration, display mode, saving (nothing to save), icons."""

    icon_name = "ARBench"

    def __init__(self, vobj):
        quietly(vobj, "Proxy", lambda: setattr(vobj, "Proxy", self))
        self.Object = vobj.Object

    def attach(self, vobj):
        from pivy import coin

        self.Object = vobj.Object
        self.root = coin.SoSeparator()
        self.build(vobj, self.root)
        vobj.addDisplayMode(self.root, DISPLAY_MODE)
        self.refresh()

    def build(self, vobj, root):
        """Add this view provider's coin nodes under `root`."""

    def refresh(self):
        """Bring the drawing up to date with the object's properties."""

    def getDisplayModes(self, vobj):
        return [DISPLAY_MODE]

    def getDefaultDisplayMode(self):
        return DISPLAY_MODE

    def setDisplayMode(self, mode):
        return mode

    def updateData(self, obj, prop):
        self.refresh()

    def onChanged(self, vobj, prop):
        pass

    def getIcon(self):
        return paths.icon(self.icon_name)

    # FreeCAD 0.20 saves proxies with __getstate__/__setstate__, 1.0+ with dumps/loads.
    def __getstate__(self):
        return None

    def __setstate__(self, state):
        return None

    def dumps(self):
        return None

    def loads(self, state):
        return None


class ViewProviderFrame(_ViewProviderBase):
    """A triad at the frame's Placement, scaled by AxisLength, dashed and greyed when Stale."""

    def __init__(self, vobj, kind: str = "feature_frame"):
        self.kind = kind
        self.icon_name = FRAME_ICONS.get(kind, "FeatureFrame")
        super().__init__(vobj)

    def __getstate__(self):
        return {"kind": self.kind}

    def __setstate__(self, state):
        self.kind = (state or {}).get("kind", "feature_frame")
        self.icon_name = FRAME_ICONS.get(self.kind, "FeatureFrame")

    dumps = __getstate__
    loads = __setstate__

    def build(self, vobj, root):
        from pivy import coin

        if "ShowLabel" not in vobj.PropertiesList:
            # off: the name shows only while the frame or its part is selected or under the pointer (labels.py)
            vobj.addProperty("App::PropertyBool", "ShowLabel", "ARBench",
                             "always draw the frame's name (else only while it or its part is selected or hovered)")
        self.transform = coin.SoTransform()
        self.scale = coin.SoScale()
        self.style = coin.SoDrawStyle()
        self.style.lineWidth = 3
        self.colours = []
        root.addChild(self.transform)
        if hasattr(coin, "SoDepthBuffer"):  # draw frames over the parts: most sit on or inside them
            on_top = coin.SoDepthBuffer()
            on_top.test = False
            root.addChild(on_top)
        label = coin.SoSeparator()
        self.label_colour = coin.SoBaseColor()
        self.label = coin.SoText2()
        label.addChild(self.label_colour)
        label.addChild(self.label)
        root.addChild(label)
        root.addChild(self.scale)
        root.addChild(self.style)
        # unit axes; cones point +y by default, so turn them onto x and z
        turns = ((coin.SbVec3f(0, 0, 1), -1.5708), (None, 0.0), (coin.SbVec3f(1, 0, 0), 1.5708))
        for i, (axis_turn, angle) in enumerate(turns):
            tip = [0.0, 0.0, 0.0]
            tip[i] = 1.0
            sep = coin.SoSeparator()
            colour = coin.SoBaseColor()
            self.colours.append(colour)
            coords = coin.SoCoordinate3()
            coords.point.setValues(0, 2, [[0.0, 0.0, 0.0], tip])
            sep.addChild(colour)
            sep.addChild(coords)
            sep.addChild(coin.SoLineSet())
            cone_at = coin.SoTranslation()
            cone_at.translation.setValue([t * 0.9 for t in tip])
            sep.addChild(cone_at)
            if axis_turn is not None:
                turn = coin.SoRotation()
                turn.rotation.setValue(coin.SbRotation(axis_turn, angle))
                sep.addChild(turn)
            cone = coin.SoCone()
            cone.height = 0.2
            cone.bottomRadius = 0.06
            sep.addChild(cone)
            root.addChild(sep)
        if self.kind == "grasp_frame":
            self.build_approach(root)

    def build_approach(self, root):
        """A grey arrow that comes in along the grasp's Approach direction and stops short of the origin."""
        from pivy import coin

        sep = coin.SoSeparator()
        colour = coin.SoBaseColor()
        colour.rgb.setValue(APPROACH_COLOUR)
        self.approach_coords = coin.SoCoordinate3()
        self.approach_cone_at = coin.SoTransform()
        cone = coin.SoCone()
        cone.height = 0.25
        cone.bottomRadius = 0.08
        for node in (colour, self.approach_coords, coin.SoLineSet(), self.approach_cone_at, cone):
            sep.addChild(node)
        root.addChild(sep)

    def refresh_approach(self):
        approach = FreeCAD.Vector(getattr(self.Object, "Approach", FreeCAD.Vector(0, 0, -1)))
        if approach.Length < 1e-12:
            return
        approach.normalize()
        start, tip = approach * -1.6, approach * -0.35
        self.approach_coords.point.setValues(0, 2, [tuple(start), tuple(tip)])
        self.approach_cone_at.translation.setValue(tuple(tip - approach * 0.125))
        self.approach_cone_at.rotation.setValue(tuple(FreeCAD.Rotation(FreeCAD.Vector(0, 1, 0), approach).Q))

    def is_stale(self) -> bool:
        return bool(getattr(self.Object, "Stale", False))

    def refresh(self):
        if not hasattr(self, "transform"):
            return
        obj = self.Object
        if _is_geo_feature(obj):
            self.transform.setToDefaults()
        else:
            # a detached copy: in 0.20 calling into obj.Placement.Rotation writes back and touches obj
            placement = FreeCAD.Placement(getattr(obj, "Placement", FreeCAD.Placement()))
            self.transform.translation.setValue(tuple(placement.Base))
            self.transform.rotation.setValue(tuple(placement.Rotation.Q))
        length = float(getattr(obj, "AxisLength", 10.0) or 10.0)
        self.scale.scaleFactor.setValue(length, length, length)
        stale = self.is_stale()
        self.style.linePattern = STALE_PATTERN if stale else SOLID_PATTERN
        for node, colour in zip(self.colours, AXIS_COLOURS):
            node.rgb.setValue(STALE_COLOUR if stale else colour)
        self.label_colour.rgb.setValue(LABEL_STALE if stale else LABEL_COLOUR)
        if hasattr(self, "approach_coords"):
            self.refresh_approach()
        self.refresh_label()

    def refresh_label(self):
        if not hasattr(self, "label"):
            return
        from arbench_workbench.gui import labels

        obj = self.Object
        text = obj.Label + (" (stale)" if self.is_stale() else "")
        self.label.string.setValue(text if labels.label_shown(obj) else "")

    def onChanged(self, vobj, prop):
        if prop == "ShowLabel":
            self.refresh()

    def updateData(self, obj, prop):
        self.refresh()
        if prop == "Placement":  # tasks between this frame and another one are drawn from its Placement
            for user in obj.InList:
                proxy = getattr(getattr(user, "ViewObject", None), "Proxy", None)
                if isinstance(proxy, ViewProviderTask):
                    proxy.refresh()

    def setEdit(self, vobj, mode=0):
        if mode != 0:
            return None
        if self.kind == "part_frame":  # it is the part's own placement: move the part instead
            return False
        import FreeCADGui

        from arbench_workbench.gui.panels import FrameOffsetPanel

        FreeCADGui.Control.showDialog(FrameOffsetPanel(vobj.Object))
        return True

    def unsetEdit(self, vobj, mode=0):
        if mode != 0:
            return None
        import FreeCADGui

        FreeCADGui.Control.closeDialog()
        return True

    def doubleClicked(self, vobj):
        if self.kind == "part_frame":
            return False
        import FreeCADGui

        FreeCADGui.ActiveDocument.setEdit(vobj.Object.Name, 0)
        return True


class ViewProviderTask(_ViewProviderBase):
    """An arrow from the moving frame to the fixed frame, coloured by task kind."""

    def __init__(self, vobj):
        super().__init__(vobj)

    @property
    def icon_name(self):  # noqa: D401  (a property so that a reloaded proxy picks the right icon)
        obj = getattr(self, "Object", None)
        return TASK_ICONS[task_kind(obj)] if obj is not None else "InsertTask"

    def build(self, vobj, root):
        from pivy import coin

        self.transform = coin.SoTransform()
        self.colour = coin.SoBaseColor()
        style = coin.SoDrawStyle()
        style.lineWidth = 4
        self.coords = coin.SoCoordinate3()
        self.cone_at = coin.SoTransform()
        self.cone = coin.SoCone()
        on_top = coin.SoAnnotation()  # drawn after the scene without depth test: visible through opaque parts
        for node in (self.transform, self.colour, style, self.coords, coin.SoLineSet(), self.cone_at, self.cone):
            on_top.addChild(node)
        root.addChild(on_top)

    def endpoints(self):
        """(start, end) in the drawing's coordinates, or None while a frame is missing: an arrow along the
        assembly direction that ends where the moving frame is when assembled (a peg's tip at the bore's
        bottom), as long as the distance between the two frames (at least the moving frame's axes)."""
        obj = self.Object
        moving, fixed = getattr(obj, "MovingFrame", None), getattr(obj, "FixedFrame", None)
        if moving is None or fixed is None:
            return None
        end = FreeCAD.Vector(moving.Placement.Base)
        span = (FreeCAD.Vector(fixed.Placement.Base) - end).Length
        length = max(span, float(getattr(moving, "AxisLength", 10.0) or 10.0))
        direction = FreeCAD.Vector(getattr(obj, "AssemblyDirection", FreeCAD.Vector(0, 0, -1)))
        if direction.Length < 1e-9:
            direction = FreeCAD.Vector(0, 0, -1)
        start = end - direction.normalize() * length
        if _is_geo_feature(obj):
            inverse = FreeCAD.Placement(obj.Placement).inverse()
            start, end = inverse.multVec(start), inverse.multVec(end)
        return start, end

    def refresh(self):
        if not hasattr(self, "coords"):
            return
        self.colour.rgb.setValue(TASK_COLOURS[task_kind(self.Object)])
        ends = self.endpoints()
        if ends is None:
            self.coords.point.setValues(0, 2, [[0, 0, 0], [0, 0, 0]])
            self.cone.height = 0.0
            return
        start, end = ends
        self.coords.point.setValues(0, 2, [tuple(start), tuple(end)])
        span = end - start
        length = span.Length
        head = max(min(length * 0.15, 15.0), 1.0)
        self.cone.height = head
        self.cone.bottomRadius = head * 0.3
        direction = FreeCAD.Vector(span) if length > 1e-9 else FreeCAD.Vector(0, 0, -1)
        turn = FreeCAD.Rotation(FreeCAD.Vector(0, 1, 0), direction)  # coin cones point along +y
        tip_base = end - direction.normalize() * (head / 2.0)
        self.cone_at.translation.setValue(tuple(tip_base))
        self.cone_at.rotation.setValue(tuple(turn.Q))


class ViewProviderSymmetry(_ViewProviderBase):
    """A symmetry annotation: only a tree entry with its icon."""

    icon_name = "Symmetry"
