"""``python -m colorshift.metadata > docs/pair-metadata.schema.json``: print the JSON Schema."""

import sys

from colorshift.metadata import json_schema_text

sys.stdout.write(json_schema_text())
