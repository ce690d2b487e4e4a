from hfvlab.cli import main

main()
