# Integration tests: gige.
