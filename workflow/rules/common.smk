# Helpers shared by the rules: the code version (so that edits in src/paperfold rerun what they shape).
from paperfold.provenance import code_version

CODE_VERSION = code_version()
