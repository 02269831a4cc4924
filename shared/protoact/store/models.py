"""Every row type, imported once so that `Base.metadata` is complete (Alembic's target)."""

from protoact.store.auth.models import ApiKey, Integration, Tenant
from protoact.store.batches.models import Batch
from protoact.store.callbacks.models import CallbackDelivery
from protoact.store.db import Base
from protoact.store.evaluations.models import Evaluation
from protoact.store.outbox import PendingTask
from protoact.store.parses.models import Approval, JobEvent, Parse, Revision
from protoact.store.protocols.models import Protocol
from protoact.store.sessions.models import ReviewerSession
from protoact.store.sim.models import SimEvaluation
from protoact.store.webhooks.models import WebhookDelivery

metadata = Base.metadata

__all__ = ["ApiKey", "Approval", "Base", "Batch", "CallbackDelivery", "Evaluation", "Integration", "JobEvent", "Parse",
           "PendingTask", "Protocol", "ReviewerSession", "Revision", "SimEvaluation", "Tenant", "WebhookDelivery",
           "metadata"]
