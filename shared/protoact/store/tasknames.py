"""Celery task names: the contract between the processes that enqueue (API, worker) and the worker
that runs them. Services never import each other; they share these strings."""

PARSE_PROTO_RAG = "protoact.parses.proto_rag"
PARSE_REFINE_CHECKER = "protoact.parses.refine_checker"
PARSE_ACT_SCHEMA = "protoact.parses.act_schema"
PARSE_STAGE_TASKS = {"proto_rag": PARSE_PROTO_RAG, "refine_checker": PARSE_REFINE_CHECKER,
                     "act_schema": PARSE_ACT_SCHEMA}

REVISION_REFINE_CHECKER = "protoact.revisions.refine_checker"
REVISION_ACT_SCHEMA = "protoact.revisions.act_schema"
REVISION_STAGE_TASKS = {"refine_checker": REVISION_REFINE_CHECKER, "act_schema": REVISION_ACT_SCHEMA}

CALLBACK_DELIVER = "protoact.callbacks.deliver"
SIM_SUBMIT = "protoact.sim.submit"
SIM_POLL = "protoact.sim.poll"
SWEEP = "protoact.maintenance.sweep"

QUEUE = "protoact"
MAINTENANCE_QUEUE = "protoact.maintenance"  # the sweep never waits behind a long batch
