# redocly lint of the served OpenAPI document (tests/contract/run.sh): the
# recommended rules, where the contract asks for more at their strictest.
extends:
  - recommended
# No usage data is sent when lint is run by hand either.
telemetry: off
rules:
  info-license: error
  info-license-strict: error
  operation-4xx-response: error
  operation-operationId: error
  operation-operationId-unique: error
  operation-operationId-url-safe: error
  security-defined: error
  no-invalid-media-type-examples: error
  no-invalid-parameter-examples: error
  no-invalid-schema-examples: error
  no-required-schema-properties-undefined: error
