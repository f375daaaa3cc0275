"""The formats the control layer consumes, for `arbench schemas`."""
from skills.atomic.spec import AtomicSkillSpec
from skills.world import WorldModel

SCHEMAS = {
    "atomic-skill.schema.json": AtomicSkillSpec,
    "world.schema.json": WorldModel,
}
