"""The master PC: sessions, the robots registry, the console, modes, Rerun recording and
viewing, and the typer CLI (`workbench`)."""
