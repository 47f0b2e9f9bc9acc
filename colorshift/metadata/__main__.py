"""Print the JSON Schema of meta.json, or with ``--markdown`` the field tables of docs/metadata.md::

    python -m colorshift.metadata > docs/pair-metadata.schema.json
    python -m colorshift.metadata --markdown
"""

import sys

if sys.argv[1:] == ["--markdown"]:
    from colorshift.metadata.docs import field_tables

    sys.stdout.write(field_tables())
elif sys.argv[1:]:
    sys.exit("usage: python -m colorshift.metadata [--markdown]")
else:
    from colorshift.metadata import json_schema_text

    sys.stdout.write(json_schema_text())
