"""The input/output layer: every file the project reads or writes goes through here.

- `cpg.io.yaml`: YAML/JSON files (networks, joint mappings, controllers, config) as UTF-8
  text, with duplicate keys, excessive nesting and YAML 1.1's number quirks refused or fixed;
- `cpg.io.tables`: CSV tables (thesis tables, stage tables, gait series and events);
- `cpg.io.config`: the pipeline config read strictly, layered and checked against its JSON schema
  (shipped in this package); the stages' cross-field checks are `cpg.protocols.config`'s;
- `cpg.io.csv`: the one CSV writer (atomic, one float format);

Every problem is a one-line `cpg.errors.UserError` naming the file, line and key.
"""
