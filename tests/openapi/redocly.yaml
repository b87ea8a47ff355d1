# ctest openapi_lint: every rule of the recommended set as an error, so a warning fails.
extends:
  - recommended-strict
