"""The formats the control layer consumes, for `arbench schemas`."""
from skills.atomic.spec import AtomicSkillSpec
from skills.contact import ContactParams
from skills.world import WorldModel

SCHEMAS = {
    "atomic-skill.schema.json": AtomicSkillSpec,
    "contact-params.schema.json": ContactParams,
    "world.schema.json": WorldModel,
}
