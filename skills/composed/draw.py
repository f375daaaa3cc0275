"""Draw a composed skill as SVG: states in run order down the left, error states down the right, every
transition (event, guard, actions), each state's skill and timeout, and each state's on_failure edge.

Self-contained (no graphviz): states are laid out along the success path found from the initial state, the
rest after it; edges are straight lines, labels at their middles, a back edge bends out to the left.
"""
from __future__ import annotations

from html import escape

from skills.composed.registry import ATOMIC_SKILLS
from skills.composed.spec import ComposedSkillSpec

BOX_W, BOX_H, ROW, ERR_X, LEFT = 260, 46, 78, 700, 150
FONT = "font-family='DejaVu Sans, sans-serif'"


def _order(spec: ComposedSkillSpec) -> list[str]:
    seen, order, name = set(), [], spec.initial
    while name not in seen and name in {s.name for s in spec.states}:
        seen.add(name)
        order.append(name)
        s = spec.state(name)
        nxt = next((t.to for t in s.transitions if t.event in ATOMIC_SKILLS[s.skill].success), None)
        if nxt is None:
            break
        name = nxt
    return order + [s.name for s in spec.states if s.name not in seen] + [spec.final]


def _label(t) -> str:
    text = t.event
    if t.guard is not None:
        text += f" [{t.guard.variable} {t.guard.op} {t.guard.value}]"
    if t.actions:
        text += " / " + ", ".join(a.command if a.type == "gripper" else a.type for a in t.actions)
    return text


def draw_svg(spec: ComposedSkillSpec, title: str | None = None) -> str:
    order = _order(spec)
    pos = {n: (LEFT, 60 + i * ROW) for i, n in enumerate(order)}
    errors = [e.name for e in spec.error_states]
    for i, n in enumerate(errors):
        pos[n] = (ERR_X, 60 + i * ROW)
    height = 60 + max(len(order), len(errors)) * ROW + 20
    out = [f"<svg xmlns='http://www.w3.org/2000/svg' width='{ERR_X + BOX_W + 40}' height='{height}' "
           f"viewBox='0 0 {ERR_X + BOX_W + 40} {height}'>",
           "<defs><marker id='arrow' viewBox='0 0 10 10' refX='10' refY='5' markerWidth='7' markerHeight='7' "
           "orient='auto-start-reverse'><path d='M0,0 L10,5 L0,10 z' fill='#333'/></marker></defs>",
           f"<text x='20' y='28' {FONT} font-size='16' font-weight='bold'>{escape(title or spec.name)}</text>"]
    edges = []
    for s in spec.states:
        for t in s.transitions:
            edges.append((s.name, t.to, _label(t), t.to in errors))
        handled = {t.event for t in s.transitions}
        rest = [e for e in ATOMIC_SKILLS[s.skill].failures if e not in handled]
        if rest:
            edges.append((s.name, s.on_failure, "on failure: " + ", ".join(rest), True))
    fanned: dict[str, int] = {}
    for a, b, label, to_error in edges:
        (x1, y1), (x2, y2) = pos[a], pos[b]
        colour = "#b22" if to_error else "#333"
        if to_error:
            k = fanned[a] = fanned.get(a, -1) + 1  # the edges leaving one state fan out, labelled at their start
            sx, sy, ex, ey = x1 + BOX_W, y1 + 8 + 12 * k, x2, y2 + BOX_H / 2
            path = f"M{sx},{sy} L{sx + 14},{sy} L{ex},{ey}"
            lx, ly = sx + 16, sy - 2
        elif y2 > y1:
            sx, sy, ex, ey = x1 + BOX_W / 2, y1 + BOX_H, x2 + BOX_W / 2, y2
            path = f"M{sx},{sy} L{ex},{ey}"
            lx, ly = sx + 6, (sy + ey) / 2 + 4
        else:  # a back edge (or a self loop): out to the left
            sx, sy, ex, ey = x1, y1 + BOX_H / 2, x2, y2 + BOX_H / 2
            bend = x1 - 60 - 10 * abs(order.index(a) - order.index(b)) if b in order else x1 - 60
            path = f"M{sx},{sy} C{bend},{sy} {bend},{ey} {ex},{ey}"
            lx, ly = bend - 4, (sy + ey) / 2
        out.append(f"<path d='{path}' fill='none' stroke='{colour}' stroke-width='1.3' marker-end='url(#arrow)'>"
                   f"<title>{escape(a)} -&gt; {escape(b)}: {escape(label)}</title></path>")
        anchor = "end" if lx < LEFT else "start"
        out.append(f"<text x='{lx}' y='{ly}' {FONT} font-size='10' fill='{colour}' text-anchor='{anchor}'>"
                   f"{escape(label)}</text>")
    for n in order:
        x, y = pos[n]
        if n == spec.final:
            out.append(f"<rect x='{x}' y='{y}' width='{BOX_W}' height='{BOX_H}' rx='23' fill='#dfd' stroke='#272' "
                       f"stroke-width='2'/><text x='{x + BOX_W / 2}' y='{y + 28}' {FONT} font-size='13' "
                       f"text-anchor='middle'>{escape(n)} (final)</text>")
            continue
        s = spec.state(n)
        fill = "#eef" if n == spec.initial else "#fff"
        timeout = s.timeout if isinstance(s.timeout, str) else f"{s.timeout:g} s"
        out.append(f"<rect x='{x}' y='{y}' width='{BOX_W}' height='{BOX_H}' rx='6' fill='{fill}' stroke='#335'/>"
                   f"<text x='{x + 8}' y='{y + 18}' {FONT} font-size='13' font-weight='bold'>{escape(n)}</text>"
                   f"<text x='{x + 8}' y='{y + 36}' {FONT} font-size='11'>{escape(s.skill)} · timeout "
                   f"{escape(str(timeout))}</text><title>{escape(s.description)}</title>")
    for e in spec.error_states:
        x, y = pos[e.name]
        out.append(f"<rect x='{x}' y='{y}' width='{BOX_W}' height='{BOX_H}' rx='6' fill='#fee' stroke='#b22'/>"
                   f"<text x='{x + 8}' y='{y + 18}' {FONT} font-size='13' font-weight='bold'>{escape(e.name)} "
                   f"(error)</text><text x='{x + 8}' y='{y + 36}' {FONT} font-size='10'>{escape(e.reason[:46])}</text>"
                   f"<title>{escape(e.reason)}</title>")
    x, y = pos[spec.initial]
    out.append(f"<circle cx='{x - 30}' cy='{y + BOX_H / 2}' r='6' fill='#333'/><path d='M{x - 24},{y + BOX_H / 2} "
               f"L{x},{y + BOX_H / 2}' stroke='#333' marker-end='url(#arrow)'/>")
    out.append("</svg>")
    return "\n".join(out) + "\n"
