"""Tools for agents: `beyond-grid tool`, a JSON-RPC 2.0 server on stdin/stdout
(`agent_tools.tool`; docs/agent.md)."""
