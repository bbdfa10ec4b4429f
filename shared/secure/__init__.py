"""The secure profile: a local certificate authority, TLS with mutual authentication on every link,
and access control at the router generated from one table (shared/secure/policy.toml)."""
