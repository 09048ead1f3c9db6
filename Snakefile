# srbp: the entry point (`snakemake --cores 2` from this folder). The workflow is defined in
# workflow/Snakefile, the Snakemake workflow catalog's standard layout.


include: "workflow/Snakefile"


# an included file's default target does not carry over to the including one
workflow.default_target = "all"
