"""Files in and out: anatomy and design files, tables, test data, moulding geometry and
the provenance every written file carries. The only layer below the applications that
opens a file."""
