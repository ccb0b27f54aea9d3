# Rules of `redocly lint` for openapi.yaml (tests/test_openapi_lint.sh).
# recommended-strict: every rule of the recommended set is an error.  On top:
# every example must validate against its schema, and no rule is downgraded
# except the three below, each for a reason.
extends:
  - recommended-strict
rules:
  no-invalid-media-type-examples:
    severity: error
    allowAdditionalProperties: false
  no-invalid-schema-examples:
    severity: error
    allowAdditionalProperties: false
  no-invalid-parameter-examples: error
  operation-operationId-unique: error
  operation-operationId-url-safe: error
  operation-summary: error
  no-ambiguous-paths: error
  # The project states no licence in its document.
  info-license: off
  # /healthz, /metrics and /openapi.yaml answer every GET (they need no key
  # and take no input), so they have no 4xx to document.
  operation-4xx-response: off
  # NotFound and MethodNotAllowed describe answers to paths and methods the
  # document does not list (no operation can reference them);
  # tests/support/openapi_validate.py checks those answers against them.
  no-unused-components: off
