"""Deployment adapters: the wire schema, the Zenoh node and the robot-side client.

Only :mod:`reactask.deploy.schema` is imported here; the Zenoh parts need the ``deploy`` extra.
"""

from .schema import (DECISION_SCHEMA, OBSERVATION_SCHEMA, SchemaError, decode_decision,
                     decode_observation, encode_decision, encode_observation)

__all__ = ["DECISION_SCHEMA", "OBSERVATION_SCHEMA", "SchemaError", "decode_decision",
           "decode_observation", "encode_decision", "encode_observation"]
