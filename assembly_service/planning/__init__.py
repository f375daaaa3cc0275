"""The planning algorithms: liaison graph, precedence by virtual disassembly, sequence, skills, plan.

    pkg, meshes = load_package_dir("cad_samples/compressor/package")
    liaison = liaison_graph(pkg, meshes)
    precedence = precedence_graph(pkg, meshes)
    plan = make_plan(pkg, meshes, precedence)
"""
from assembly_service.planning.cell import CellConfig, default_cell, load_cell
from assembly_service.planning.errors import BlockedTaskError, PlanningError, PrecedenceCycleError, SubassemblyError
from assembly_service.planning.generated import generated_stack
from assembly_service.planning.liaison import LiaisonGraph, liaison_graph
from assembly_service.planning.loading import load_package_dir
from assembly_service.planning.plan import Plan, PlanEntry, make_plan
from assembly_service.planning.precedence import PrecedenceGraph, precedence_graph
from assembly_service.planning.skills import SkillSelectionRules

__all__ = [
    "BlockedTaskError", "CellConfig", "LiaisonGraph", "Plan", "PlanEntry", "PlanningError", "PrecedenceCycleError",
    "PrecedenceGraph", "SkillSelectionRules", "SubassemblyError", "default_cell", "generated_stack", "liaison_graph", "load_cell",
    "load_package_dir", "make_plan", "precedence_graph",
]
