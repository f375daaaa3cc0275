"""Plan on server: export the active document, plan it on the arbench planner, show the plan, execute it.

The planner is reached with the standard library's HTTP client only (FreeCAD's Python has no project
packages). Its URL and optional token come from the workbench preferences
(User parameter:BaseApp/Preferences/Mod/ARBench: PlannerUrl, PlannerToken). Problems come back as RFC 9457
problem+json; the panel lists each one and selects the part, frame or task it names.
"""
from __future__ import annotations

import json
import os
import shutil
import tempfile
import urllib.error
import urllib.request
import webbrowser

import FreeCAD

PREFERENCES = "User parameter:BaseApp/Preferences/Mod/ARBench"
DEFAULT_PLANNER_URL = "http://127.0.0.1:8000"
TIMEOUT_S = 300.0
NAMED_KEYS = ("part", "frame", "task", "feature")  # problem item members that name a document element


class PlannerProblem(Exception):
    """A problem+json answer (or a local failure put in the same shape)."""

    def __init__(self, problem: dict) -> None:
        super().__init__(problem.get("detail") or problem.get("title") or "the planner refused the request")
        self.problem = problem


def preferences() -> tuple:
    params = FreeCAD.ParamGet(PREFERENCES)
    url = params.GetString("PlannerUrl", "") or DEFAULT_PLANNER_URL
    return url.rstrip("/"), params.GetString("PlannerToken", "") or None


class PlannerClient:
    def __init__(self, url: str, token=None, timeout: float = TIMEOUT_S) -> None:
        self.url, self.token, self.timeout = url.rstrip("/"), token, timeout

    def call(self, method: str, path: str, body: bytes = None, content_type: str = "application/json") -> dict:
        req = urllib.request.Request(self.url + path, data=body, method=method)
        req.add_header("Accept", "application/json, application/problem+json")
        if body is not None:
            req.add_header("Content-Type", content_type)
        if self.token:
            req.add_header("Authorization", "Bearer " + self.token)
        try:
            with urllib.request.urlopen(req, timeout=self.timeout) as resp:
                return json.loads(resp.read().decode("utf-8"))
        except urllib.error.HTTPError as exc:
            raise PlannerProblem(_problem_of(exc)) from None
        except (urllib.error.URLError, OSError) as exc:
            raise PlannerProblem({"title": "planner unreachable", "status": 0,
                                  "detail": "cannot reach the planner at {}: {}".format(self.url, exc),
                                  "errors": []}) from None

    def json(self, method: str, path: str, doc: dict) -> dict:
        return self.call(method, path, json.dumps(doc).encode("utf-8"))


def _problem_of(exc) -> dict:
    raw = exc.read().decode("utf-8", "replace")
    try:
        problem = json.loads(raw)
    except ValueError:
        problem = None
    if not isinstance(problem, dict):
        problem = {"title": exc.reason or "HTTP error", "detail": raw[:500] or str(exc)}
    problem.setdefault("status", exc.code)
    problem.setdefault("errors", [])
    return problem


def export_to_zip(doc) -> tuple:
    """The document exported as a package zip in a temporary folder: (zip path, assembly.json content, folder)."""
    from arbench_workbench import core

    folder = tempfile.mkdtemp(prefix="arbench-plan-")
    path = os.path.join(folder, "package.zip")
    try:
        content = core.export_package(doc, path, as_zip=True)
    except Exception as exc:
        shutil.rmtree(folder, ignore_errors=True)
        raise PlannerProblem({"title": "export failed", "status": 0, "detail": str(exc), "errors": []}) from None
    return path, content, folder


def plan_document(doc, client: PlannerClient) -> dict:
    """Export, upload, precedence graph, plan: {package, assembly, precedence, plan}."""
    path, content, folder = export_to_zip(doc)
    try:
        with open(path, "rb") as f:
            data = f.read()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    try:
        assembly = client.call("POST", "/v1/assemblies", data, "application/zip")
        precedence = client.call("GET", assembly["links"]["precedence_graph"])
        plan = client.json("POST", assembly["links"]["plans"], {})
    except PlannerProblem as exc:
        exc.problem["package"] = content
        raise
    return {"package": content, "assembly": assembly, "precedence": precedence, "plan": plan}


def execute_plan(client: PlannerClient, plan: dict) -> dict:
    """Start an execution of the plan; the execution resource (with its viewer_url)."""
    path = (plan.get("links") or {}).get("executions") or "/v1/plans/{}/executions".format(plan["id"])
    return client.json("POST", path, {})


# -- what the panel says (plain text and HTML, no Qt) --------------------------------------------------
def plan_rows(result: dict) -> list:
    """Per task in sequence order: (n, task, skill, why, force N, dither Nm)."""
    doc = result["plan"]["plan"]
    entries = {e["task"]: e for e in doc.get("entries", [])}
    rows = []
    for i, task in enumerate(doc.get("sequence", []), 1):
        e = entries.get(task, {})
        skill = e.get("skill") or (e.get("composed_skill") or {}).get("name") or "?"
        why = (e.get("selection") or {}).get("reason") or ""
        process = e.get("process_parameters") or {}
        rows.append((i, task, skill, why, process.get("insertion_force"), process.get("dither_amplitude")))
    return rows


def precedence_lines(result: dict) -> list:
    edges = result["precedence"].get("edges", [])
    if not edges:
        return ["no precedence constraints: any order of the tasks is feasible"]
    return ["{} before {} ({})".format(e["before"], e["after"], e.get("reason", "")) for e in edges]


def _num(v, unit: str) -> str:
    return "{:.3g} {}".format(v, unit) if isinstance(v, (int, float)) else "-"


def plan_html(result: dict) -> str:
    esc = _escape
    out = ["<h3>Precedence graph</h3><ul>"] + ["<li>{}</li>".format(esc(line)) for line in precedence_lines(result)]
    out += ["</ul><h3>Sequence</h3><table border='1' cellspacing='0' cellpadding='3'>",
            "<tr><th>#</th><th>task</th><th>skill</th><th>why</th><th>force</th><th>dither</th></tr>"]
    for n, task, skill, why, force, dither in plan_rows(result):
        out.append("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>".format(
            n, esc(task), esc(skill), esc(why), _num(force, "N"), _num(dither, "N m")))
    out.append("</table>")
    return "".join(out)


def _escape(text) -> str:
    return str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def problem_lines(problem: dict) -> list:
    head = "{} ({}): {}".format(problem.get("title", "problem"), problem.get("status", "?"), problem.get("detail", ""))
    lines = [head]
    for item in problem.get("errors", []):
        where = item.get("pointer") or ""
        named = ", ".join("{} {}".format(k, item[k]) for k in NAMED_KEYS if item.get(k))
        lines.append("  {}{}: {}".format(where, " [" + named + "]" if named else "", item.get("detail", "")))
    return lines


def named_elements(problem: dict) -> list:
    """Names of the document elements a problem points at: its items' part/frame/task members, and the
    element its JSON pointer reaches in the exported assembly.json (e.g. /frames/3 -> that frame's name)."""
    names = []
    package = problem.get("package") or {}
    for item in problem.get("errors", []):
        for key in NAMED_KEYS:
            if item.get(key):
                names.append(str(item[key]))
        target = _resolve_pointer(package, item.get("pointer") or "")
        if isinstance(target, dict) and target.get("name"):
            names.append(str(target["name"]))
    return list(dict.fromkeys(names))


def _resolve_pointer(doc, pointer: str):
    """The deepest object with a name on the way down the pointer (a field pointer reaches its element)."""
    node, found = doc, None
    for token in [t.replace("~1", "/").replace("~0", "~") for t in pointer.split("/")[1:]]:
        if isinstance(node, list) and token.isdigit() and int(token) < len(node):
            node = node[int(token)]
        elif isinstance(node, dict) and token in node:
            node = node[token]
        else:
            break
        if isinstance(node, dict) and node.get("name"):
            found = node
    return found


def select_named(doc, names: list) -> list:
    """Select the document objects whose package names are `names`; returns the labels selected."""
    import FreeCADGui

    from arbench_workbench.core import frames as fr

    FreeCADGui.Selection.clearSelection()
    chosen = []
    for obj in doc.Objects:
        try:
            name = fr.object_name(obj)
        except Exception:
            name = obj.Name
        if name in names or obj.Label in names:
            FreeCADGui.Selection.addSelection(obj)
            chosen.append(obj.Label)
    return chosen


# -- the task panel -------------------------------------------------------------------------------------
def open_url(url: str) -> None:
    webbrowser.open(url)


class PlanPanel:
    """FreeCAD task panel: the plan (or the problems), and Execute."""

    def __init__(self, doc, client: PlannerClient) -> None:
        from PySide import QtGui
        try:
            from PySide import QtWidgets
        except ImportError:
            QtWidgets = QtGui
        self.doc, self.client = doc, client
        self.result, self.problem, self.execution = None, None, None
        self.selected = []
        self.form = QtWidgets.QWidget()
        self.form.setObjectName("ARBenchPlanPanel")
        self.form.setWindowTitle("Plan on server")
        layout = QtWidgets.QVBoxLayout(self.form)
        self.header = QtWidgets.QLabel("planner: " + client.url)
        self.view = QtWidgets.QTextBrowser()
        self.view.setObjectName("ARBenchPlanView")
        self.problems = QtWidgets.QListWidget()
        self.problems.setObjectName("ARBenchPlanProblems")
        self.problems.itemClicked.connect(lambda _item: self.select_problem_elements())
        self.execute_button = QtWidgets.QPushButton("Execute")
        self.execute_button.setObjectName("ARBenchPlanExecute")
        self.execute_button.clicked.connect(self.execute)
        self.status = QtWidgets.QLabel("")
        self.status.setObjectName("ARBenchPlanStatus")
        self.status.setWordWrap(True)
        for w in (self.header, self.view, self.problems, self.execute_button, self.status):
            layout.addWidget(w)
        self.refresh()

    def refresh(self) -> None:
        self.result, self.problem = None, None
        try:
            self.result = plan_document(self.doc, self.client)
        except PlannerProblem as exc:
            self.show_problem(exc.problem)
            return
        self.problems.clear()
        self.problems.hide()
        self.view.setHtml(plan_html(self.result))
        self.execute_button.setEnabled(True)
        self.status.setText("plan {}: {} tasks".format(self.result["plan"]["id"], len(plan_rows(self.result))))

    def show_problem(self, problem: dict) -> None:
        self.problem = problem
        self.execute_button.setEnabled(self.result is not None)
        self.problems.show()
        self.problems.clear()
        for line in problem_lines(problem):
            self.problems.addItem(line)
        for line in problem_lines(problem):
            FreeCAD.Console.PrintError("ARBench: plan on server: {}\n".format(line))
        self.select_problem_elements()

    def select_problem_elements(self) -> None:
        if self.problem is not None:
            self.selected = select_named(self.doc, named_elements(self.problem))

    def execute(self) -> None:
        if self.result is None:
            return
        try:
            self.execution = execute_plan(self.client, self.result["plan"])
        except PlannerProblem as exc:
            self.show_problem(exc.problem)
            return
        url = self.execution.get("viewer_url")
        self.status.setText("execution {} {}; viewer {}".format(
            self.execution.get("id"), self.execution.get("status", ""), url or "(none)"))
        if url:
            open_url(url)

    def getStandardButtons(self):
        from PySide import QtGui
        try:
            from PySide import QtWidgets
        except ImportError:
            QtWidgets = QtGui
        return int(QtWidgets.QDialogButtonBox.Close)

    def reject(self):
        import FreeCADGui

        FreeCADGui.Control.closeDialog()
        return True


class PlanOnServerCommand:
    name = "ARBench_PlanOnServer"

    def GetResources(self):
        from arbench_workbench.gui import paths

        return {"Pixmap": paths.icon("Export"), "MenuText": "Plan on server",
                "ToolTip": "Export the document, plan it on the arbench planner (preferences: PlannerUrl), show "
                           "the precedence graph, sequence, skills and fuzzy parameters, and execute it",
                "CmdType": "NoTransaction"}

    def IsActive(self):
        import FreeCADGui

        return FreeCAD.ActiveDocument is not None and not FreeCADGui.Control.activeDialog()

    def Activated(self):
        import FreeCADGui

        doc = FreeCAD.ActiveDocument
        if doc is None:
            return
        url, token = preferences()
        self.panel = PlanPanel(doc, PlannerClient(url, token))
        FreeCADGui.Control.showDialog(self.panel)
