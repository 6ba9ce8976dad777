"""The cpsdsl grammar, shipped inside the installed package as `cpsdsl.grammar`."""
