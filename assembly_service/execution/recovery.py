"""The recovery policy: what the planner side asks the executor to try after a machine ends in an error state.

In order, up to the executor's attempt limit:
1. insertion or screwing failed while the part is held (stalled, excess force, timeout, no contact): re-localise
   the fixed part with the camera (the hole may not be where the CAD says) and retry from the stand-off with
   adjusted process parameters (less force, more dither);
2. a second failure of the same kind: the alternative skill of the task type, if there is one (position control
   for a force-controlled insertion and back), from the stand-off, else the adjusted parameters again;
3. the grasp failed (nothing held): re-localise the moving part and start the machine over.
Each choice says why. Anything else (a release or a motion that failed): no recovery.
"""
from __future__ import annotations

from assembly_service.planning.composed import task_machine
from assembly_service.planning.plan import Plan, PlanEntry
from skills.executor import Failure, Recovery

FORCE_FACTOR = 0.8    # insertion force times this on a retry (less force)
DITHER_FACTOR = 1.5   # dither amplitude times this on a retry (more dither)
PROCESS_ERRORS = {"insertion_stalled", "insertion_tipped", "insertion_jammed", "excess_force", "insertion_failed",
                  "no_contact", "cross_threaded", "thread_not_found", "screw_failed"}
RESTART_AT = "prehole"
ALTERNATIVE = {"grasp_and_insert": "grasp_and_insert_position", "grasp_and_insert_position": "grasp_and_insert"}


def recovery_policy(plan: Plan):
    entries = {e.task: e for e in plan.entries}

    def recover(f: Failure) -> Recovery | None:
        entry = entries.get(f.task.task)
        if entry is None:  # a tool change: nothing to adjust
            return None
        if f.error_state == "grasp_failed" and not f.holding:
            return Recovery(machine=f.machine, start_state=f.machine.initial, kind="relocalise",
                            why=f"the grasp missed ({f.reason}): re-localise '{entry.moving_part}' and grasp again",
                            locate=[entry.moving_part])
        if f.error_state not in PROCESS_ERRORS or not f.holding or RESTART_AT not in {s.name for s in f.machine.states}:
            return None
        alt = ALTERNATIVE.get(f.machine.name)
        if f.attempt >= 2 and alt is not None and alt in entry.selection.candidates:
            return Recovery(machine=_machine(plan, entry, alt, 1.0, 1.0), start_state=RESTART_AT,
                            kind="alternative_skill", why=f"{f.error_state} again ({f.reason}): the alternative "
                            f"skill {alt}, from the stand-off")
        force, dither = FORCE_FACTOR ** f.attempt, DITHER_FACTOR ** f.attempt
        machine = _machine(plan, entry, f.machine.name, force, dither)
        detail = ""
        if "insertion_force" in machine.parameters:
            detail = (f"; force {machine.parameters['insertion_force']:.1f} N, "
                      f"dither {machine.parameters['dither_amplitude']:.2f} N m")
        return Recovery(machine=machine, start_state=RESTART_AT, kind="retry_adjusted", locate=[entry.fixed_part],
                        why=f"{f.error_state} in state '{f.state}' ({f.reason}): retract to the stand-off, re-localise "
                            f"'{entry.fixed_part}', retry with less force and more dither{detail}")

    return recover


def _machine(plan: Plan, entry: PlanEntry, skill: str, force: float, dither: float):
    process = entry.process_parameters
    if process is not None:
        process = process.model_copy(update={"insertion_force": process.insertion_force * force,
                                             "dither_amplitude": process.dither_amplitude * dither})
    choice = entry.selection.model_copy(update={"skill": skill})
    return task_machine(choice, entry.application_parameters, process, plan.rules, entry.task)
